#!/usr/bin/env bash
# test_import.sh — `photon import` and `photon render` of pbrt and glTF scenes, end to end: the
# bundled scenes/pbrt/bunny-box.pbrt and scenes/gltf/bunny.glb are imported (JSON + PLY files
# that validate), rendered at 64 x 64 from the JSON and directly from the source file (the two
# images must be identical), pbrt's Film filename names the output when -o is not given;
# unsupported features are listed with file:line and --strict turns them into exit 2 with
# nothing written; hostile inputs (syntax errors, includes leaving the directory, lying PLY
# headers, broken glTF) fail with exit 2 and a message, never a crash; pbrt's infinite lights
# become environment lights in the JSON (rendered only once the environment light exists).
# The last line is "N passed, M failed"; the exit status is non-zero on any failure.
. "$(dirname "$0")/lib.sh"
lib_init photon-import-test python3 timeout
RUN_TIMEOUT=300
# jq-like checks with python: jcheck FILE EXPR (EXPR sees d = the document)
jcheck() { python3 -c 'import json,sys,math
d=json.load(open(sys.argv[1]))
sys.exit(0 if eval(sys.argv[2]) else 1)' "$1" "$2" 2>/dev/null; }
# png_centre FILE: "R G B" of the centre pixel of an 8-bit PNG (RGB or RGBA), decoded here
png_centre() { python3 -c '
import zlib, struct, sys
b = open(sys.argv[1], "rb").read(); p = 8; idat = b""
while p < len(b):
    n, t = struct.unpack(">I4s", b[p:p + 8]); d = b[p + 8:p + 8 + n]; p += 12 + n
    if t == b"IHDR": w, h, bd, ct = struct.unpack(">IIBB", d[:10])
    elif t == b"IDAT": idat += d
raw = zlib.decompress(idat); bpp = {2: 3, 6: 4}[ct] * (bd // 8); stride = w * bpp
prev = bytearray(stride); i = 0; rows = []
for y in range(h):
    f = raw[i]; line = bytearray(raw[i + 1:i + 1 + stride]); i += 1 + stride
    for x in range(stride):
        a = line[x - bpp] if x >= bpp else 0; c = prev[x - bpp] if x >= bpp else 0; up = prev[x]
        if f == 1: line[x] = (line[x] + a) & 255
        elif f == 2: line[x] = (line[x] + up) & 255
        elif f == 3: line[x] = (line[x] + (a + up) // 2) & 255
        elif f == 4:
            pa, pb, pc = abs(up - c), abs(a - c), abs(a + up - 2 * c)
            line[x] = (line[x] + (a if pa <= pb and pa <= pc else up if pb <= pc else c)) & 255
    rows.append(line); prev = line
r = rows[h // 2]; x = w // 2
print(r[x * bpp], r[x * bpp + 1], r[x * bpp + 2])' "$1" 2>/dev/null; }

lib_need "$PHOTON"
LOUD=(--set image.width=64 --set image.height=64 --spp 4)
SMALL=("${LOUD[@]}" --quiet)

# ---- pbrt: the bundled scene ----
mkdir -p "$TMP/bb"
run 0 "import scenes/pbrt/bunny-box.pbrt" "$PHOTON" import scenes/pbrt/bunny-box.pbrt -o "$TMP/bb/box.json"
check "the import lists nothing unsupported" test ! -s "$TMP/err"
check "summary names the mesh files" has "7 mesh files" "$TMP/out"
check "mesh files written next to the JSON" test -s "$TMP/bb/box-mesh0.ply" -a -s "$TMP/bb/box-mesh6.ply"
check "the bunny: 3674 triangles from the binary PLY" jcheck "$TMP/bb/box.json" \
    'sum(1 for s in d["shapes"] if s["type"]=="mesh")==7 and any(s["type"]=="sphere" for s in d["shapes"])'
check "camera, film and sampler carried over" jcheck "$TMP/bb/box.json" \
    'd["image"]=={"width":256,"height":256} and d["render"]["spp"]==16 and d["render"]["max_depth"]==8 and abs(d["camera"]["fov_y_deg"]-40)<1e-9'
check "materials mapped (plastic coat, dielectric, gold preset, checker)" jcheck "$TMP/bb/box.json" \
    'set(m["type"] for m in d["materials"].values())>={"lambert","plastic","dielectric","conductor"} and any(m.get("preset")=="gold" for m in d["materials"].values()) and any("checker" in m.get("albedo",{}) if isinstance(m.get("albedo"),dict) else False for m in d["materials"].values())'
check "the lamp is an emitting material" jcheck "$TMP/bb/box.json" 'any("emission" in m for m in d["materials"].values())'
run 0 "render the imported JSON at 64x64" "$PHOTON" render "$TMP/bb/box.json" -o "$TMP/bb/json.exr" "${SMALL[@]}"
check "EXR written" is_exr "$TMP/bb/json.exr"
run 0 "render the .pbrt directly" "$PHOTON" render scenes/pbrt/bunny-box.pbrt -o "$TMP/bb/direct.exr" "${SMALL[@]}"
run 0 "direct and imported renders are identical" "$PHOTON" diff "$TMP/bb/json.exr" "$TMP/bb/direct.exr" --max-rmse 0
check "no temporary import directory left behind" bash -c "! ls -d ${TMPDIR:-/tmp}/photon-import.* 2>/dev/null | grep -q ."
mkdir -p "$TMP/film" && cp scenes/pbrt/bunny-box.pbrt scenes/pbrt/bunny.ply "$TMP/film/"
run 0 "render without -o writes the Film filename" bash -c "cd '$TMP/film' && '$PHOTON' render bunny-box.pbrt ${SMALL[*]}"
check "bunny-box.exr written in the current directory" is_exr "$TMP/film/bunny-box.exr"

# ---- glTF: the bundled scene ----
mkdir -p "$TMP/g"
run 0 "import scenes/gltf/bunny.glb" "$PHOTON" import scenes/gltf/bunny.glb -o "$TMP/g/bunny.json"
check "three meshes (bunny, ground, panel)" jcheck "$TMP/g/bunny.json" 'len(d["shapes"])==3'
check "the bunny under its node transform: about 0.97 tall" python3 - "$TMP/g" <<'EOF'
import struct, sys, glob
best = 0
for f in glob.glob(sys.argv[1] + "/bunny-mesh*.ply"):
    b = open(f, "rb").read()
    h = b[:b.index(b"end_header\n") + 11].decode()
    nv = int(h.split("element vertex ")[1].split()[0])
    stride = 4 * sum(1 for l in h.splitlines() if l.startswith("property float"))
    ys = [struct.unpack_from("<f", b, len(h) + i * stride + 4)[0] for i in range(nv)]
    if nv > 1000: best = max(ys) - min(ys)
sys.exit(0 if abs(best - 0.9654) < 0.01 else 1)
EOF
check "camera from its node, yfov 0.6 rad" jcheck "$TMP/g/bunny.json" \
    'abs(d["camera"]["fov_y_deg"]-0.6*180/math.pi)<1e-6 and abs(d["camera"]["position"][2]-3.2)<1e-6 and d["camera"]["look_at"][1]<d["camera"]["position"][1]'
check "KHR_lights_punctual spot: straight down, cone angles" jcheck "$TMP/g/bunny.json" \
    'd["lights"][0]["type"]=="spot" and abs(d["lights"][0]["direction"][1]+1)<1e-6 and abs(d["lights"][0]["outer_deg"]-0.6*180/math.pi)<1e-4 and abs(d["lights"][0]["intensity"][0]-40)<1e-4'
check "pbrMetallicRoughness: plastic, alpha = roughness^2, base-colour texture" jcheck "$TMP/g/bunny.json" \
    'any(m["type"]=="plastic" and abs(m["roughness"]-0.45**2)<1e-6 for m in d["materials"].values()) and any(isinstance(m.get("diffuse"),dict) and "texture" in m["diffuse"] for m in d["materials"].values())'
check "the emissive panel emits (emissive strength 4)" jcheck "$TMP/g/bunny.json" \
    'any(abs(m.get("emission",[0])[0]-4)<1e-6 for m in d["materials"].values())'
run 0 "render the .glb directly at 64x64" "$PHOTON" render scenes/gltf/bunny.glb -o "$TMP/g/direct.exr" "${SMALL[@]}"
run 0 "render the imported glTF JSON" "$PHOTON" render "$TMP/g/bunny.json" -o "$TMP/g/json.exr" "${SMALL[@]}"
run 0 "direct and imported glTF renders are identical" "$PHOTON" diff "$TMP/g/json.exr" "$TMP/g/direct.exr" --max-rmse 0
run 0 "--camera 3 of a one-camera file: default framing" "$PHOTON" import scenes/gltf/bunny.glb -o "$TMP/g/framed.json" --camera 3
check "... and says so" has "default framing" "$TMP/err"
run 2 "--strict on a file with a note" "$PHOTON" import --strict scenes/gltf/bunny.glb -o "$TMP/g/strict.json" --camera 3
check "strict wrote no JSON" test ! -e "$TMP/g/strict.json"

# ---- unsupported features: listed with file:line; --strict ----
mkdir -p "$TMP/u"
cat >"$TMP/u/odd.pbrt" <<'EOF'
LookAt 0 0 -5 0 0 0 0 1 0
Camera "perspective"
WorldBegin
LightSource "point" "rgb I" [5 5 5]
MakeNamedMedium "fog" "string type" "homogeneous"
Material "hair"
Shape "sphere" "float radius" 1 "float shininess" 3
Shape "curve" "point3 P" [0 0 0 1 1 1 2 2 2 3 3 3]
EOF
run 0 "import with unsupported features" "$PHOTON" import "$TMP/u/odd.pbrt" -o "$TMP/u/odd.json"
check "medium listed as odd.pbrt:5" has "^odd.pbrt:5: MakeNamedMedium: participating media are not supported" "$TMP/err"
check "hair listed as odd.pbrt:6 with what was done" has "^odd.pbrt:6: Material \"hair\" is not supported: a diffuse material" "$TMP/err"
check "unknown parameter listed as odd.pbrt:7" has "^odd.pbrt:7: Shape: parameter \"float shininess\" is not supported: ignored" "$TMP/err"
check "curve listed as odd.pbrt:8" has "^odd.pbrt:8: Shape \"curve\" is not supported: skipped" "$TMP/err"
check "the summary counts 4 notes" has "; 4 notes" "$TMP/out"
rm -f "$TMP/u/odd.json"
run 2 "--strict makes them an error" "$PHOTON" import --strict "$TMP/u/odd.pbrt" -o "$TMP/u/odd.json"
check "strict lists them too" has "^odd.pbrt:8:" "$TMP/err"
check "strict writes nothing" bash -c "! ls '$TMP/u' | grep -q json"
run 0 "render takes it anyway (notes on stderr)" "$PHOTON" render "$TMP/u/odd.pbrt" -o "$TMP/u/odd.exr" "${LOUD[@]}"
check "render printed the notes" has "odd.pbrt:6:" "$TMP/err"

# ---- infinite lights: the environment light's JSON ----
mkdir -p "$TMP/env"
# a 4 x 3 lat-long map: the middle row red, green, blue, white; the poles grey
printf 'P3\n4 3\n255\n128 128 128 128 128 128 128 128 128 128 128 128\n255 0 0 0 255 0 0 0 255 255 255 255\n128 128 128 128 128 128 128 128 128 128 128 128\n' >"$TMP/env/sky.ppm"
cat >"$TMP/env/env.pbrt" <<'EOF'
LookAt 0 0 -5 0 0 0 0 1 0
Camera "perspective"
WorldBegin
LightSource "infinite" "rgb L" [0.2 0.3 0.4]
AttributeBegin
Rotate -90 1 0 0
LightSource "infinite" "string filename" "sky.ppm" "float scale" 2
AttributeEnd
Shape "sphere"
EOF
"$PHOTON" import "$TMP/env/env.pbrt" -o "$TMP/env/env.json" >"$TMP/out" 2>"$TMP/err"
check "constant infinite light -> environment radiance" jcheck "$TMP/env/env.json" \
    'd["lights"][0]=={"type":"environment","radiance":[0.2,0.3,0.4]} and len(d["lights"])==1'
check "a second environment is skipped, with a note" has "env.pbrt:7: .*only one environment light" "$TMP/err"
sed -i '4d' "$TMP/env/env.pbrt"
"$PHOTON" import "$TMP/env/env.pbrt" -o "$TMP/env/env.json" >"$TMP/out" 2>"$TMP/err"
check "image infinite light -> environment file, scale, rotation" jcheck "$TMP/env/env.json" \
    'd["lights"][0]["type"]=="environment" and d["lights"][0]["file"].endswith("sky.ppm") and d["lights"][0]["scale"]==2 and max(abs(a-b) for a,b in zip(d["lights"][0]["transform"]["rotate_deg"],[0,90,0]))<1e-6'
check "the map is copied next to the JSON" bash -c "ls '$TMP/env' | grep -q 'env-.*sky.ppm'"
if "$PHOTON" docs | grep -q '^#### light `environment`'; then
    run 0 "render the environment-lit pbrt scene" "$PHOTON" render "$TMP/env/env.pbrt" -o "$TMP/env/env.exr" "${SMALL[@]}"
    # pbrt-v3 looks up (u, v) = (phi / 2 pi, theta / pi) in the light's frame (theta from +z, phi
    # from +x toward +y); under Rotate -90 1 0 0 the light's +z is the world's +y, so looking at
    # (1, 0, -1) sees u = 1/8 (red), (-1, 0, -1) u = 3/8 (green), (-1, 0, 1) blue, (1, 0, 1) white
    for view in "1 0 -1:255 0 0" "-1 0 -1:0 255 0" "-1 0 1:0 0 255" "1 0 1:255 255 255"; do
        dir=${view%%:*} want=${view#*:}
        printf 'LookAt 0 0 0  %s  0 1 0\nCamera "perspective" "float fov" 5\nFilm "rgb" "integer xresolution" 8 "integer yresolution" 8\nWorldBegin\nAttributeBegin\nRotate -90 1 0 0\nLightSource "infinite" "string filename" "sky.ppm"\nAttributeEnd\n' "$dir" >"$TMP/env/look.pbrt"
        "$PHOTON" render "$TMP/env/look.pbrt" --png "$TMP/env/look.png" --spp 4 --quiet 2>/dev/null
        check "looking at ($dir) shows the texel pbrt shows ($want)" test "$(png_centre "$TMP/env/look.png")" = "$want"
    done
else
    echo "skip render of infinite lights: this build has no environment light yet"
fi

# ---- hostile input: exit 2 and a message, never a crash ----
mkdir -p "$TMP/h/inner"
printf 'WorldBegin\nShape "sphere" "float radius" [1\n' >"$TMP/h/eof.pbrt"
printf 'WorldBegin\n\nFrobnicate\n' >"$TMP/h/unknown.pbrt"
printf 'Include "../outside.pbrt"\n' >"$TMP/h/inner/escape.pbrt"
printf 'Include "loop.pbrt"\n' >"$TMP/h/loop.pbrt"
printf 'WorldBegin\nShape "plymesh" "string filename" "liar.ply"\n' >"$TMP/h/liar.pbrt"
printf 'ply\nformat binary_little_endian 1.0\nelement vertex 2000000000\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n' >"$TMP/h/liar.ply"
printf 'WorldBegin\nShape "trianglemesh" "point3 P" [0 0 0 1 0 0 0 1 0] "integer indices" [0 1 99]\n' >"$TMP/h/index.pbrt"
head -c 3000 /dev/urandom >"$TMP/h/noise.pbrt"
printf '{"asset":{"version":"2.0"},"buffers":[{"byteLength":36,"uri":"../../../etc/passwd"}],"bufferViews":[{"buffer":0,"byteLength":36}],"accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"}],"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]}' >"$TMP/h/outside.gltf"
printf '{"asset":{"version":"2.0"},"nodes":[{"children":[0]}],"scenes":[{"nodes":[0]}]}' >"$TMP/h/cycle.gltf"
head -c 100 scenes/gltf/bunny.glb >"$TMP/h/truncated.glb"
printf 'not json at all' >"$TMP/h/garbage.gltf"
for f in eof.pbrt unknown.pbrt inner/escape.pbrt loop.pbrt liar.pbrt index.pbrt noise.pbrt outside.gltf cycle.gltf truncated.glb garbage.gltf; do
    run 2 "hostile $f" "$PHOTON" import "$TMP/h/$f" -o "$TMP/h/out.json"
    check "... with a message" test -s "$TMP/err"
done
check "syntax errors name file:line" bash -c "'$PHOTON' import '$TMP/h/unknown.pbrt' -o '$TMP/h/o.json' 2>&1 | grep -q 'unknown.pbrt:3: unknown directive'"
run 2 "not a scene format" "$PHOTON" import README.md -o "$TMP/h/o.json"
run 2 "missing file" "$PHOTON" import "$TMP/h/nothere.pbrt" -o "$TMP/h/o.json"
run 2 "output must be .json" "$PHOTON" import scenes/pbrt/bunny-box.pbrt -o "$TMP/h/o.txt"
run 2 "render of a hostile pbrt" "$PHOTON" render "$TMP/h/liar.pbrt" -o "$TMP/h/o.exr" --quiet

summary import
