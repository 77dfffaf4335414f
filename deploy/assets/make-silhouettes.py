#!/usr/bin/env python3
"""Builds worker/assets/silhouettes/NotoEmoji-Silhouettes.ttf: the monochrome
Noto Emoji glyphs (OFL-1.1) that the built-in mask library rasterises.

Source: the npm package @fontsource/noto-emoji, whose woff2 files are slices of
one font split by Unicode range. Each needed slice is subset to the needed
emoji (outlines only, no layout tables), then the subsets are merged.

Usage: deploy/assets/make-silhouettes.py [NPM_PACKAGE_DIR] [WEIGHT]
       (defaults: /tmp/npm/node_modules/@fontsource/noto-emoji, 700)
Keep EMOJI in sync with worker/src/mask/shapes.rs.
"""
import json, os, re, sys, tempfile
from fontTools import subset
from fontTools.merge import Merger
from fontTools.ttLib import TTFont

PKG = sys.argv[1] if len(sys.argv) > 1 else "/tmp/npm/node_modules/@fontsource/noto-emoji"
WEIGHT = sys.argv[2] if len(sys.argv) > 2 else "700"
OUT = os.path.join(os.path.dirname(__file__), "../../worker/assets/silhouettes/NotoEmoji-Silhouettes.ttf")

# The emoji of every built-in shape (see shapes.rs), as code points.
EMOJI = [
    0x1F988, 0x1F41F, 0x1F40B, 0x1F42C, 0x1F419, 0x1F408, 0x1F415, 0x1F407, 0x1F42B, 0x1F42A,
    0x1F40E, 0x1F405, 0x1F406, 0x1F418, 0x1F426, 0x1F985, 0x1F989, 0x1F986, 0x1F427, 0x1F98B,
    0x1F40C, 0x1F422, 0x1F40D, 0x1F980, 0x1F99E, 0x1F404, 0x1F416, 0x1F401, 0x1F992, 0x1F998,
    0x1F333, 0x1F334, 0x1F335, 0x1F332, 0x26F0, 0x1F3D4, 0x2615, 0x1F34E, 0x1F350, 0x2B50,
    0x2764, 0x1F319, 0x2601, 0x2602, 0x1F3E0, 0x1F680, 0x2708, 0x1F697, 0x1F6B2, 0x1F511,
    0x1F3B8, 0x1F514, 0x1F995, 0x1F996, 0x1F98E, 0x1F982, 0x1F577, 0x1F987, 0x1F413, 0x1F9A2,
    0x1F9A9, 0x1F99C, 0x1F411, 0x1F410, 0x1F98C, 0x1F98F, 0x1F99B, 0x1F40A, 0x1F9AD, 0x1F990,
    0x1F991, 0x1F41C, 0x1F41D, 0x1F344, 0x1F34C, 0x1F341, 0x1F337, 0x2600, 0x26A1, 0x1F525,
    0x1F4A7, 0x1F451, 0x26F5, 0x2693, 0x1F4A1, 0x1F3C6, 0x1F409, 0x1F40A, 0x1F54A, 0x1F9A5,
    0x1F9A6, 0x1F9A8, 0x1F43F, 0x1F993, 0x1F999, 0x1F40F, 0x1F417, 0x1F403, 0x1F402, 0x1F986,
]


def ranges(spec):
    for part in spec.split(","):
        a, _, b = part.strip()[2:].partition("-")
        yield int(a, 16), int(b or a, 16)


def main():
    wanted = sorted(set(EMOJI))
    slices = json.load(open(os.path.join(PKG, "unicode.json")))
    by_slice = {}
    for cp in wanted:
        for key, spec in slices.items():
            if any(a <= cp <= b for a, b in ranges(spec)):
                by_slice.setdefault(key.strip("[]"), []).append(cp)
                break
        else:
            sys.exit(f"U+{cp:04X} is in no slice of {PKG}")
    tmp = tempfile.mkdtemp()
    parts = []
    for key, cps in sorted(by_slice.items()):
        src = os.path.join(PKG, "files", f"noto-emoji-{key}-{WEIGHT}-normal.woff2")
        font = TTFont(src)
        opts = subset.Options()
        opts.layout_features = []
        opts.drop_tables += ["GSUB", "GPOS", "GDEF", "STAT", "vhea", "vmtx", "gasp"]
        opts.name_IDs = [0, 1, 2, 3, 4, 5, 6]
        opts.notdef_outline = False
        opts.flavor = None
        s = subset.Subsetter(opts)
        s.populate(unicodes=cps)
        s.subset(font)
        path = os.path.join(tmp, f"{key}.ttf")
        font.flavor = None
        font.save(path)
        parts.append(path)
    merged = Merger().merge(parts)
    merged.save(OUT)
    have = set(TTFont(OUT).getBestCmap())
    missing = [f"U+{cp:04X}" for cp in wanted if cp not in have]
    print(f"{OUT}: {os.path.getsize(OUT)} bytes, {len(wanted) - len(missing)} emoji", "missing: " + " ".join(missing) if missing else "")


if __name__ == "__main__":
    main()
