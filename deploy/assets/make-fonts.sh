#!/bin/sh
# Regenerates the fonts embedded in the engine (worker/assets/fonts/), all OFL-1.1.
# Needs: Debian fonts-league-spartan fonts-noto-core fonts-noto-cjk; PyPI fonttools brotli.
# The CJK files are TEST SUBSETS (a few hundred characters); full fonts are found
# on the system at run time (see worker/src/text/font.rs).
set -eu
cd "$(dirname "$0")/../../worker/assets/fonts"
SYS=/usr/share/fonts

cp "$SYS/opentype/league-spartan/LeagueSpartan-Black.otf" .

# Arabic: the Arabic blocks plus digits and joiners, keeping every layout feature
# (joining forms live in GSUB, mark positions in GPOS).
pyftsubset "$SYS/truetype/noto/NotoSansArabic-Bold.ttf" \
  --unicodes='U+0020,U+0030-0039,U+0600-06FF,U+0750-077F,U+08A0-08FF,U+FB50-FDFF,U+FE70-FEFF,U+200C-200F,U+25CC' \
  --layout-features='*' --glyph-names --no-hinting --desubroutinize \
  --output-file=NotoSansArabic-Bold-subset.ttf

# CJK: the words the tests and examples use, common animal / object words, digits.
ZH='鲨鱼猫兔子骆驼马鸟狐狸鱼狗老虎大象蝴蝶树山杯子鲸鱼海豚章鱼龟蛇蟹牛猪鼠熊长颈鹿袋鼠鹰猫头鹰鸭企鹅蜗牛花草月亮星云伞房子火箭飞机汽车自行车钥匙吉他铃铛苹果梨心太阳水火木石龙羊鹿蜜蜂蚂蚁蜘蛛恐龙仙人掌椰子人口日中国字爱'
JA='のアンさめうさぎねこらくだうまとりきつねいぬさかなくじらいるかたこかめへびかにうしぶたねずみくまきりんわしふくろうあひるぺんぎんちょうかたつむりやまきはなつきほしくもかさいえろけっとひこうきくるまかぎりんごなしこころサメウサギネコラクダウマトリキツネイヌサカナクジライルカタコカメヘビカニウシブタネズミクマキリンワシペンギンゾウトラロケットギターカップ猫犬鳥魚馬兎象虎鮫鯨亀蛇蟹牛豚鼠熊鷲梟木山花月星雲傘家車鍵心日本語'
KO='가한글상어고양이토끼낙타말새여우물고기개호랑이코끼리나비나무산컵고래돌고래문어거북뱀게소돼지쥐곰기린캥거루독수리부엉이오리펭귄달팽이꽃달별구름우산집로켓비행기자동차자전거열쇠기타종사과배하트해불용양사슴벌개미거미공룡선인장한국어사랑'
for spec in "2 SC $ZH" "0 JP $JA" "1 KR $KO"; do
  set -- $spec
  pyftsubset "$SYS/opentype/noto/NotoSansCJK-Bold.ttc" --font-number="$1" \
    --text="$3" --unicodes='U+0020,U+0030-0039' \
    --layout-features='*' --no-hinting \
    --output-file="NotoSansCJK$2-Bold-subset.otf"
done
ls -l
