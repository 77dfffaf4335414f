#!/usr/bin/env python3
"""Builds the built-in mask library, offline, from registry packages:

  worker/assets/silhouettes/NotoEmoji-Silhouettes.ttf   every accepted emoji's glyph
  worker/assets/silhouettes/shapes.tsv                  the index: names and keywords
  worker/assets/silhouettes/selection.md                what was left out, and why

Sources (installed with `npm install` into NPM_DIR, see deploy/assets/README.md):
  @fontsource/noto-emoji 5.3.2       monochrome Noto Emoji, OFL-1.1 (woff2 slices of one font)
  emojibase-data 17.0.0              the emoji list, its groups and order, MIT
  cldr-annotations-full 49.0.0       CLDR names and keywords, Unicode-3.0
  cldr-annotations-derived-full 49.0.0   the same for sequences, Unicode-3.0
Python: fonttools, freetype-py (rasterising), numpy, scipy (morphology), pillow (the sheet).

Which emoji become shapes (every figure is printed and written to selection.md):
1. by kind: not flags, skin-tone or hair components, keycaps, letters and numbers,
   punctuation, maths, currency, arrows, media buttons, zodiac signs or other text-like
   symbols (emojibase groups and subgroups, see EXCLUDED_SUBGROUPS);
2. by shape, measured on the glyph rasterised at 256 px and filled as the engine fills
   a mask (holes filled, largest piece): see `verdict`. The 108 hand-checked shapes of
   deploy/assets/curated-shapes.tsv are always kept, under their names and synonyms.

Usage: deploy/assets/make-silhouettes.py [NPM_DIR] [--sheet PNG]
       (default NPM_DIR: /tmp/npm/node_modules)
"""
import json, os, random, re, sys, unicodedata

import numpy as np
from fontTools.fontBuilder import FontBuilder
from fontTools.pens.boundsPen import BoundsPen
from fontTools.pens.freetypePen import FreeTypePen
from fontTools.ttLib import TTFont
from scipy import ndimage
from scipy.spatial import ConvexHull

HERE = os.path.dirname(os.path.abspath(__file__))
OUT_DIR = os.path.join(HERE, "../../worker/assets/silhouettes")
CURATED = os.path.join(HERE, "curated-shapes.tsv")
WEIGHT = "700"
LANGS = ["en", "zh", "ja", "ko", "ar"]
SIDE = 256

EXCLUDED_GROUPS = {"flags", "component", None}
# Text-like symbols: characters drawn as signs, not objects with an outline of their own.
EXCLUDED_SUBGROUPS = {
    "keycap", "alphanum", "punctuation", "math", "currency", "av-symbol", "zodiac", "gender",
}

# The shape rule (measured on the filled, largest piece; see `measure`).
MIN_LARGEST_SHARE = 0.80   # the largest piece (the one the engine keeps) holds ≥ 80% of the filled ink
MIN_THICKNESS = 0.045      # its widest inscribed disc has a radius ≥ 4.5% of the canvas
MAX_BLOBNESS = 0.86        # ... and it is not a featureless blob: solidity (area / convex hull) times
                           # how well a plain figure fits it (the larger of its IoU with its moment
                           # ellipse and its bounding-box fill) below 0.86; a disc or a rounded
                           # square scores ~0.95, a head-and-shoulders bust 0.85-0.88, a heart 0.78


def read_curated():
    """(name, emoji, synonyms) of the hand-checked shapes, in their order."""
    rows = []
    for line in open(CURATED, encoding="utf-8"):
        if line.startswith("#") or not line.strip():
            continue
        name, emoji, syn = (line.rstrip("\n").split("\t") + [""])[:3]
        rows.append((name, emoji, [s for s in syn.split(",") if s]))
    return rows


def plain(s):
    """The CLDR key of an emoji: without variation selectors."""
    return s.replace("\ufe0f", "").replace("\ufe0e", "")


def library_name(label):
    """A CLDR English name as a library name: lowercase ASCII letters, digits, spaces,
    apostrophes and hyphens (names travel in thumbnail URLs)."""
    s = unicodedata.normalize("NFKD", label.replace("\u2019", "'"))
    s = "".join(c for c in s if not unicodedata.combining(c)).lower()
    s = re.sub(r"[^a-z0-9' -]+", " ", s)
    return " ".join(s.split())


class Glyphs:
    """Every glyph of the font's slices, found by the emoji (a codepoint or a
    sequence, through the slices' ligatures)."""

    def __init__(self, pkg):
        files = os.path.join(pkg, "@fontsource/noto-emoji/files")
        self.fonts = {}
        self.by_seq = {}
        for f in sorted(os.listdir(files)):
            m = re.fullmatch(rf"noto-emoji-(\d+)-{WEIGHT}-normal\.woff2", f)
            if not m:
                continue
            key = m.group(1)
            font = TTFont(os.path.join(files, f))
            self.fonts[key] = font
            cmap = font.getBestCmap()
            rev = {}
            for cp, g in cmap.items():
                rev.setdefault(g, cp)
                self.by_seq.setdefault((cp,), (key, g))
            if "GSUB" not in font:
                continue
            for lookup in font["GSUB"].table.LookupList.Lookup:
                for st in lookup.SubTable:
                    if lookup.LookupType == 7:
                        st = st.ExtSubTable
                    for first, ligs in getattr(st, "ligatures", {}).items():
                        for lig in ligs:
                            parts = [first] + list(lig.Component)
                            if all(p in rev for p in parts):
                                seq = tuple(rev[p] for p in parts if rev[p] not in (0xFE0F, 0xFE0E))
                                self.by_seq.setdefault(seq, (key, lig.LigGlyph))

    def find(self, emoji):
        return self.by_seq.get(tuple(ord(c) for c in plain(emoji)))

    def glyphset(self, key):
        return self.fonts[key].getGlyphSet()


def rasterise(glyphs, ref):
    """The glyph filling 90% of a SIDE² raster, nonzero fill (as the engine draws it), alpha > ½."""
    key, name = ref
    g = glyphs.glyphset(key)[name]
    bp = BoundsPen(glyphs.glyphset(key))
    g.draw(bp)
    if bp.bounds is None:
        return None
    x0, y0, x1, y1 = bp.bounds
    s = SIDE * 0.9 / max(x1 - x0, y1 - y0, 1)
    pen = FreeTypePen(glyphs.glyphset(key))
    g.draw(pen)
    dx = SIDE / 2 - (x0 + x1) / 2 * s
    dy = SIDE / 2 - (y0 + y1) / 2 * s
    a = pen.array(width=SIDE, height=SIDE, transform=(s, 0, 0, s, dx, dy))
    return a > 0.5


def measure(bitmap):
    """The figures the rule decides on, on the engine's mask: holes filled, largest piece."""
    if bitmap is None or not bitmap.any():
        return None
    filled = ndimage.binary_fill_holes(bitmap)
    labels, n = ndimage.label(filled)
    sizes = np.bincount(labels.ravel())[1:]
    big = labels == (np.argmax(sizes) + 1)
    area = float(big.sum())
    ys, xs = np.nonzero(big)
    corners = np.concatenate([np.stack([xs + dx, ys + dy], 1) for dx in (0, 1) for dy in (0, 1)])
    hull = ConvexHull(corners).volume
    # The ellipse of the same second moments, and how much of it the object covers.
    cx, cy = xs.mean(), ys.mean()
    cov = np.cov(np.stack([xs - cx, ys - cy])) + np.eye(2) / 12
    inv = np.linalg.inv(cov)
    yy, xx = np.mgrid[0:SIDE, 0:SIDE]
    d = np.stack([xx - cx, yy - cy], -1)
    inside = np.einsum("...i,ij,...j->...", d, inv, d) <= 4.0
    ellipse_iou = float((inside & big).sum() / (inside | big).sum())
    box = (xs.max() - xs.min() + 1) * (ys.max() - ys.min() + 1)
    return {
        "pieces": int(n),
        "largest_share": area / float(filled.sum()),
        "fill_gain": area / max(float((bitmap & big).sum()), 1.0),
        "solidity": area / hull,
        "ellipse_iou": ellipse_iou,
        "box_fill": area / box,
        "thickness": float(ndimage.distance_transform_edt(big).max()) / SIDE,
        "fraction": area / SIDE**2,
        "mask": big,
    }


def verdict(m):
    """None when the measured shape is a silhouette, else the reason it is not."""
    if m is None:
        return "no outline"
    if m["largest_share"] < MIN_LARGEST_SHARE:
        return "several pieces"
    if m["thickness"] < MIN_THICKNESS:
        return "thin line art"
    if blobness(m) >= MAX_BLOBNESS:
        return "disc or oval blob" if m["ellipse_iou"] >= m["box_fill"] else "rectangle blob"
    return None


def blobness(m):
    """1 for a disc, an ellipse or a rectangle; lower the more the outline has of its own."""
    return m["solidity"] * max(m["ellipse_iou"], m["box_fill"])


def annotations(pkg):
    """CLDR per language: emoji (no variation selectors) → (name, keywords)."""
    out = {}
    for lang in LANGS:
        table = {}
        for part, root in (("cldr-annotations-derived-full", "annotationsDerived"), ("cldr-annotations-full", "annotations")):
            path = os.path.join(pkg, part, root, lang, "annotations.json")
            for k, v in json.load(open(path, encoding="utf-8"))[root]["annotations"].items():
                name = (v.get("tts") or [""])[0]
                table[plain(k)] = (name, v.get("default", []))
        out[lang] = table
    return out


def clean(words):
    return [w for w in dict.fromkeys(" ".join(x.replace("\t", " ").replace("|", " ").split()) for x in words) if w]


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    sheet = sys.argv[sys.argv.index("--sheet") + 1] if "--sheet" in sys.argv else None
    if sheet in args:
        args.remove(sheet)
    pkg = args[0] if args else "/tmp/npm/node_modules"
    glyphs = Glyphs(pkg)
    ann = annotations(pkg)
    meta = json.load(open(os.path.join(pkg, "emojibase-data/meta/groups.json")))
    data = json.load(open(os.path.join(pkg, "emojibase-data/en/data.json"), encoding="utf-8"))
    data.sort(key=lambda e: e.get("order", 1 << 30))

    curated = read_curated()
    curated_emoji = {plain(e): (n, s) for n, e, s in curated}
    taken = {w for n, _, s in curated for w in [n, *s]}
    counts = {}
    accepted, rejected = [], []  # (emoji, name, measures | None, why)
    seen = set()
    for e in data:
        emoji = e["emoji"]
        key = plain(emoji)
        if key in seen:
            continue
        seen.add(key)
        group = meta["groups"].get(str(e.get("group")))
        sub = meta["subgroups"].get(str(e.get("subgroup")))
        ref = glyphs.find(emoji)
        if key in curated_emoji:
            continue
        why = None
        if group != "flags" and 0x1F1E6 <= ord(key[0]) <= 0x1F1FF:
            why = "kind: regional indicator"
        elif group in EXCLUDED_GROUPS:
            why = f"kind: {group or 'no group'}"
        elif sub in EXCLUDED_SUBGROUPS:
            why = f"kind: {sub}"
        elif ref is None:
            why = "no glyph in the font"
        m = None
        if why is None:
            m = measure(rasterise(glyphs, ref))
            why = verdict(m)
        counts[why] = counts.get(why, 0) + 1
        row = (emoji, ref, m, why, sub)
        (rejected if why else accepted).append(row)

    # The index: curated first (their names, synonyms and order), then the rest in emoji order.
    rows, curated_misses = [], []
    for name, emoji, syn in curated:
        ref = glyphs.find(emoji)
        if ref is None:
            sys.exit(f"curated shape {name}: {emoji} has no glyph")
        why = verdict(measure(rasterise(glyphs, ref)))
        if why:  # the rule's check against the shapes chosen by eye: kept all the same
            curated_misses.append(f"{name} {emoji} ({why})")
        rows.append((name, emoji, syn, ref))
    print(f"  hand-checked shapes the rule would leave out: {len(curated_misses)} {' '.join(curated_misses)}")
    for emoji, ref, _, _, _ in accepted:
        base = library_name(ann["en"].get(plain(emoji), ("",))[0] or "")
        if not base:
            counts["no English name"] = counts.get("no English name", 0) + 1
            continue
        name, k = base, 2
        while name in taken:
            name, k = f"{base} {k}", k + 1
        taken.add(name)
        rows.append((name, emoji, [], ref))

    write_font(glyphs, rows)
    write_index(rows, ann)
    write_selection(rows, curated, counts, rejected, curated_misses)
    if sheet:
        contact_sheet(sheet, accepted, rejected, ann)


def write_font(glyphs, rows):
    """One font: .notdef, then glyph i (1-based) = the index's row i, then the components
    composites use. Simple glyphs are copied as they are, so outlines stay bit-identical."""
    order, table, metrics = [".notdef"], {}, {}
    from fontTools.ttLib.tables._g_l_y_f import Glyph
    table[".notdef"] = Glyph()
    metrics[".notdef"] = (0, 0)
    pending = []
    for i, (_, _, _, (key, name)) in enumerate(rows):
        new = f"s{i + 1}"
        order.append(new)
        pending.append((new, key, name))
    names = {}
    while pending:
        new, key, name = pending.pop(0)
        font = glyphs.fonts[key]
        g = font["glyf"][name]
        g.expand(font["glyf"])
        import copy
        g = copy.deepcopy(g)
        if g.isComposite():
            for c in g.components:
                ck = (key, c.glyphName)
                if ck not in names:
                    names[ck] = f"c{len(names)}"
                    order.append(names[ck])
                    pending.append((names[ck], key, c.glyphName))
                c.glyphName = names[ck]
        table[new] = g
        metrics[new] = font["hmtx"][name]
    fb = FontBuilder(2048, isTTF=True)
    fb.setupGlyphOrder(order)
    cmap = {}
    for i, (_, emoji, _, _) in enumerate(rows):
        p = plain(emoji)
        if len(p) == 1:
            cmap.setdefault(ord(p), f"s{i + 1}")
    fb.setupCharacterMap(cmap)
    fb.setupGlyf(table)
    fb.setupHorizontalMetrics(metrics)
    fb.setupHorizontalHeader(ascent=1900, descent=-500)
    fb.setupNameTable({"familyName": "Noto Emoji Silhouettes", "styleName": "Bold",
                       "copyright": "Copyright 2013 Google LLC (subset: MSTypography mask library)",
                       "licenseDescription": "SIL Open Font License 1.1"})
    fb.setupOS2()
    fb.setupPost()
    path = os.path.join(OUT_DIR, "NotoEmoji-Silhouettes.ttf")
    fb.save(path)
    print(f"{path}: {os.path.getsize(path)} bytes, {len(rows)} shapes")


def write_index(rows, ann):
    path = os.path.join(OUT_DIR, "shapes.tsv")
    with open(path, "w", encoding="utf-8", newline="\n") as f:
        f.write("# made by deploy/assets/make-silhouettes.py from Noto Emoji (OFL-1.1) and Unicode CLDR 49 (Unicode-3.0)\n")
        f.write("# glyph\temoji\tname\tsynonyms (,)" + "".join(f"\t{l} name\t{l} keywords (|)" for l in LANGS) + "\n")
        for i, (name, emoji, syn, _) in enumerate(rows):
            cols = [str(i + 1), emoji, name, ",".join(syn)]
            for lang in LANGS:
                n, kw = ann[lang].get(plain(emoji), ("", []))
                n = clean([n])
                cols += [n[0] if n else "", "|".join(clean(kw))]
            f.write("\t".join(cols) + "\n")
    print(f"{path}: {os.path.getsize(path)} bytes")


def write_selection(rows, curated, counts, rejected, curated_misses):
    path = os.path.join(OUT_DIR, "selection.md")
    total = sum(counts.values())
    acc = counts.get(None, 0) - counts.get("no English name", 0)
    with open(path, "w", encoding="utf-8") as f:
        f.write("# Which emoji are shapes (written by deploy/assets/make-silhouettes.py)\n\n")
        f.write(f"{len(rows)} shapes: {len(curated)} hand-checked (deploy/assets/curated-shapes.tsv) and "
                f"{acc} of the other {total} emoji of emojibase-data 17 that pass the rule.\n\n")
        f.write("| verdict | emoji |\n|---|---|\n")
        for why, n in sorted(counts.items(), key=lambda x: (x[0] is not None, -x[1])):
            f.write(f"| {why or 'accepted'} | {n} |\n")
        f.write(f"\nRule (measured at {SIDE} px, holes filled, largest piece): largest piece ≥ {MIN_LARGEST_SHARE:.0%} "
                f"of the ink; widest inscribed disc radius ≥ {MIN_THICKNESS:.1%} of the canvas; not a convex blob "
                f"(solidity × max(moment-ellipse IoU, bounding-box fill) < {MAX_BLOBNESS}).\n\n")
        f.write(f"Of the {len(curated)} hand-checked shapes, the rule would leave out {len(curated_misses)} "
                f"(kept all the same): {', '.join(curated_misses) or 'none'}.\n\n")
        f.write("Left out by kind or for want of a glyph:\n\n")
        for why in sorted({r[3] for r in rejected if r[2] is None}):
            f.write(f"- {why}: {' '.join(r[0] for r in rejected if r[3] == why)}\n")
        f.write("\nLeft out by shape:\n\n")
        for emoji, _, m, why, _ in rejected:
            if m is not None:
                f.write(f"- {emoji} {why}: blobness {blobness(m):.2f}, share {m['largest_share']:.2f}, thickness {m['thickness']:.3f}, "
                        f"solidity {m['solidity']:.2f}, ellipse {m['ellipse_iou']:.2f}, box {m['box_fill']:.2f}\n")
    print(f"{path}: {os.path.getsize(path)} bytes")
    for why, n in sorted(counts.items(), key=lambda x: str(x[0])):
        print(f"  {why or 'accepted'}: {n}")


def contact_sheet(path, accepted, rejected, ann, n_acc=100, n_rej=50, cell=96):
    from PIL import Image, ImageDraw
    rng = random.Random(12)
    acc = rng.sample(accepted, min(n_acc, len(accepted)))
    rej = rng.sample([r for r in rejected if r[2] is not None], min(n_rej, sum(r[2] is not None for r in rejected)))
    cols = 15
    lines = (len(acc) + cols - 1) // cols + (len(rej) + cols - 1) // cols + 1
    img = Image.new("RGB", (cols * cell, lines * (cell + 14)), "white")
    d = ImageDraw.Draw(img)
    y = 0
    for group, colour in ((acc, (0, 0, 0)), (rej, (170, 0, 0))):
        for i, (emoji, _, m, why, _) in enumerate(group):
            x, yy = (i % cols) * cell, y + (i // cols) * (cell + 14)
            mask = Image.fromarray(((~m["mask"]) * 255).astype(np.uint8)).resize((cell - 8, cell - 8))
            img.paste(mask, (x + 4, yy + 2))
            label = library_name(ann["en"].get(plain(emoji), ("?",))[0])[:16]
            d.text((x + 2, yy + cell - 4), label, fill=colour)
            if why:
                d.text((x + 2, yy + 2), why[:18], fill=colour)
        y += ((len(group) + cols - 1) // cols) * (cell + 14) + 14
    img.save(path)
    print(f"{path}: {len(acc)} accepted, {len(rej)} rejected")


if __name__ == "__main__":
    main()
