#!/usr/bin/env bash
# test_bundles.sh — per-job edits of stored scenes over real HTTP: a job's "patch" (RFC 7386 JSON
# merge patch) on a bundled scene is validated like a full scene (errors name "patch.<field>"),
# and the photon key is recomputed from the patched scene: a camera-only patch hits the photon-map
# cache, a material patch misses, and the patched camera really moves the image. Scene bundles
# (tar, tar.gz, zip bodies with scene.json, job.json, meshes, textures, environment images) render
# the same pixels as the CLI on the same files. Starts
# bin/photond on a free loopback port with a temporary data dir. The last line is
# "N passed, M failed[, K skipped]"; the exit status is non-zero on any failure.
. "$(dirname "$0")/lib.sh"
lib_init photond-bundles curl python3
lib_need "$PHOTOND"
DAEMON_OPTS=(--max-queue 6 --max-body-mb 1 --max-job-mb 256)

echo "# photond bundle/patch test (tmp $TMP)"
start_daemon || { echo "0 passed, 1 failed"; exit 1; }
INTEGRATORS=$(curl -s --max-time 5 "$BASE/v1/health" | python3 -c 'import json,sys; print(" ".join(json.load(sys.stdin)["integrators"]))')

R='"render":{"integrator":"photonmap","spp":1,"seed":3,"photons":{"global":4000,"caustic":2000},"final_gather":{"rays":8}},"image":{"width":24,"height":24},"outputs":["exr"]'

# ---- validation: a patch is checked exactly like a full scene ----
post_job "{\"scene_name\":\"cornell-specular\",\"patch\":[1]}"
check "patch that is not an object: 400 naming patch ($CODE)" [ "$CODE" = 400 -a "$(jget "$TMP/body" 'd["error"]["field"]')" = patch ]
post_job "{\"scene_name\":\"cornell-specular\",\"patch\":{\"camera\":{\"fov_y_deg\":-5}}}"
f=$(jget "$TMP/body" 'd["error"]["field"]')
check "patched camera with a bad fov: 400 naming patch.camera.fov_y_deg ($CODE $f)" [ "$CODE" = 400 -a "$f" = patch.camera.fov_y_deg ]
post_job "{\"scene_name\":\"cornell-specular\",\"patch\":{\"materials\":{\"red\":{\"albedo\":[2,0,0]}}}}"
f=$(jget "$TMP/body" 'd["error"]["field"]')
check "patched material out of range: 400 naming patch.materials.red.albedo ($CODE $f)" [ "$CODE" = 400 -a "${f#patch.materials.red}" != "$f" ]
post_job "{\"scene_name\":\"cornell-specular\",\"patch\":{\"camera\":null}}"
f=$(jget "$TMP/body" 'd["error"]["field"]')
check "patch deleting the camera: 400 naming patch.camera ($CODE $f)" [ "$CODE" = 400 -a "$f" = patch.camera ]
post_job "{\"scene_name\":\"cornell-specular\",\"patch\":{\"camera\":{\"zoom\":2}}}"
f=$(jget "$TMP/body" 'd["error"]["field"]')
check "patch with an unknown camera key: 400 ($CODE $f)" [ "$CODE" = 400 -a "$f" = patch.camera.zoom ]
post_job "{\"scene_name\":\"cornell-specular\",\"camera\":{\"fov_y_deg\":30}}"
check "top-level camera is still an unknown key (use patch): 400 ($CODE)" [ "$CODE" = 400 -a "$(jget "$TMP/body" 'd["error"]["field"]')" = camera ]

# exr_attr FILE NAME: a string attribute of an EXR header (name\0 "string"\0 int32 size, bytes)
exr_attr() { python3 -c 'import sys,struct
b=open(sys.argv[1],"rb").read(); k=sys.argv[2].encode()+b"\0string\0"; i=b.find(k)
if i<0: print(""); sys.exit()
i+=len(k); n=struct.unpack("<i",b[i:i+4])[0]; print(b[i+4:i+4+n].decode())' "$1" "$2"; }

# ---- the photon key follows the patched scene ----
if echo " $INTEGRATORS " | grep -q " photonmap "; then
    declare -A PK VK
    for name in base cam mat; do
        case $name in
        base) P='{}' ;;
        cam) P='{"camera":{"position":[378,273,-800],"fov_y_deg":30}}' ;;
        mat) P='{"materials":{"red":{"albedo":[0.2,0.6,0.1]}}}' ;;
        esac
        post_job "{\"scene_name\":\"cornell-specular\",\"patch\":$P,$R}"
        if [ "$CODE" != 202 ]; then bad "patch $name: submit answered $CODE: $(head -c 300 "$TMP/body")"; continue; fi
        st=$(wait_for "$ID" 120 done failed cancelled)
        req GET "/v1/jobs/$ID"
        pc=$(jget "$TMP/body" 'd["stats"]["photon_cache"]')
        req GET "/v1/jobs/$ID/result.exr"
        cp "$TMP/body" "$TMP/$name.exr"
        PK[$name]=$(exr_attr "$TMP/$name.exr" photon_key)
        VK[$name]=$(exr_attr "$TMP/$name.exr" view_key)
        case $name in
        base) check "patch {}: done, photon-map miss ($st, $pc)" [ "$st" = done -a "$pc" = miss ] ;;
        cam) check "camera-only patch: done, photon-map cache hit ($st, $pc)" [ "$st" = done -a "$pc" = hit ] ;;
        mat) check "material patch: done, photon-map cache miss ($st, $pc)" [ "$st" = done -a "$pc" = miss ] ;;
        esac
    done
    if [ -n "${PK[base]}" ]; then
        check "camera patch keeps the photon key, changes the view key" [ "${PK[cam]}" = "${PK[base]}" -a "${VK[cam]}" != "${VK[base]}" ]
        check "material patch changes the photon key" [ "${PK[mat]}" != "${PK[base]}" ]
    else
        bad "photon/view keys are not in the result EXR header"
    fi
    if [ -x "$PHOTON" ] && ! "$PHOTON" diff 2>&1 | grep -q "unknown command"; then
        differs() { ! "$PHOTON" diff "$1" "$2" --max-rmse 0 >/dev/null 2>&1; }
        check "the patched camera moves the image (diff base vs cam fails at rmse 0)" differs "$TMP/base.exr" "$TMP/cam.exr"
        # the same patch through the CLI's --set gives the same pixels as the daemon
        if "$PHOTON" render "$ROOT/scenes/cornell-specular.json" -o "$TMP/cam.cli.exr" --integrator photonmap --spp 1 --seed 3 \
            --set image.width=24 --set image.height=24 --set render.photons.global=4000 --set render.photons.caustic=2000 \
            --set render.final_gather.rays=8 --set 'camera.position=[378,273,-800]' --set camera.fov_y_deg=30 --quiet >/dev/null 2>&1; then
            check "daemon patch == CLI --set (photon diff --max-rmse 0)" "$PHOTON" diff "$TMP/cam.exr" "$TMP/cam.cli.exr" --max-rmse 0
        else
            bad "local CLI render with the same camera failed"
        fi
    fi
else
    skip "patch photon cache (integrator photonmap is not registered)"
fi

# ---- bundles: a scene with meshes, textures and an environment image, as tar, tar.gz and zip ----
python3 - "$ROOT/scenes" "$TMP" <<'PY'
import io, json, os, sys, tarfile, zipfile
scenes, out = sys.argv[1], sys.argv[2]
files = {}
for name in ("sky-torus", "cornell-textured"):
    s = json.load(open("%s/%s.json" % (scenes, name)))
    refs = set()
    def walk(o):
        if isinstance(o, dict):
            for k, v in o.items():
                if k in ("file", "image", "texture") and isinstance(v, str) and "/" in v:
                    refs.add(v)
                walk(v)
        elif isinstance(o, list):
            for v in o: walk(v)
    walk(s)
    entries = [("scene.json", json.dumps(s).encode()),
               ("job.json", json.dumps({"image": {"width": 24, "height": 24}, "render": {"spp": 2, "seed": 5},
                                        "outputs": ["exr"]}).encode())]
    entries += [(r, open(os.path.join(scenes, r), "rb").read()) for r in sorted(refs)]
    for kind, mode in (("tar", "w"), ("tgz", "w:gz")):
        buf = io.BytesIO()
        with tarfile.open(fileobj=buf, mode=mode) as tf:
            for n, d in entries:
                ti = tarfile.TarInfo(n); ti.size = len(d); tf.addfile(ti, io.BytesIO(d))
        open("%s/%s.%s" % (out, name, kind), "wb").write(buf.getvalue())
    with zipfile.ZipFile("%s/%s.zip" % (out, name), "w", zipfile.ZIP_DEFLATED) as zf:
        for n, d in entries: zf.writestr(n, d)
    print(name, " ".join(sorted(refs)))
PY
for s in sky-torus cornell-textured; do
    "$PHOTON" render "$ROOT/scenes/$s.json" -o "$TMP/$s.cli.exr" --spp 2 --seed 5 \
        --set image.width=24 --set image.height=24 --quiet >/dev/null 2>&1 || bad "$s: local CLI render failed"
    for kind in tar tgz zip; do
        case $kind in tar) ct=application/x-tar ;; tgz) ct=application/gzip ;; zip) ct=application/zip ;; esac
        req POST /v1/jobs -H "Content-Type: $ct" --data-binary "@$TMP/$s.$kind"
        ID=$(jget "$TMP/body" 'd["id"]')
        if [ "$CODE" != 202 ]; then bad "$s.$kind: submit answered $CODE: $(head -c 300 "$TMP/body")"; continue; fi
        st=$(wait_for "$ID" 120 done failed cancelled)
        check "$s.$kind bundle: job done ($st)" [ "$st" = done ]
        check "$s.$kind bundle: the files are in the job's directory" [ -f "$DATA/jobs/$ID/bundle/scene.json" ]
        req GET "/v1/jobs/$ID/result.exr"
        cp "$TMP/body" "$TMP/$s.$kind.exr"
        check "$s.$kind bundle: daemon EXR == CLI render of the same files (rmse 0)" \
            "$PHOTON" diff "$TMP/$s.$kind.exr" "$TMP/$s.cli.exr" --max-rmse 0
    done
done
# ---- multipart/form-data bodies (curl -F): the same scene, files streamed part by part ----
(
    cd "$ROOT/scenes" || exit 1
    req POST /v1/jobs -F scene=@sky-torus.json \
        -F 'job={"image":{"width":24,"height":24},"render":{"spp":2,"seed":5},"outputs":["exr"]}' \
        -F models/torus.obj=@models/torus.obj -F models/crate.obj=@models/crate.obj \
        -F models/crate.png=@models/crate.png -F models/sky.hdr=@models/sky.hdr
    echo "$CODE" >"$TMP/mp.code"
)
CODE=$(cat "$TMP/mp.code")
ID=$(jget "$TMP/body" 'd["id"]')
if [ "$CODE" = 202 ]; then
    st=$(wait_for "$ID" 120 done failed cancelled)
    check "multipart (curl -F) job: done ($st)" [ "$st" = done ]
    check "multipart job: the parts are files of the job's directory" \
        cmp -s "$DATA/jobs/$ID/bundle/models/torus.obj" "$ROOT/scenes/models/torus.obj"
    req GET "/v1/jobs/$ID/result.exr"
    cp "$TMP/body" "$TMP/mp.exr"
    check "multipart job: daemon EXR == CLI render of the same files (rmse 0)" \
        "$PHOTON" diff "$TMP/mp.exr" "$TMP/sky-torus.cli.exr" --max-rmse 0
else
    bad "multipart job: submit answered $CODE: $(head -c 300 "$TMP/body")"
fi
mp_err() { # mp_err DESC WANT_CODE WANT_FIELD curl-args...
    local d=$1 wc=$2 wf=$3
    shift 3
    req POST /v1/jobs "$@"
    local f
    f=$(jget "$TMP/body" 'd["error"]["field"]')
    check "$d: $wc naming ${wf:-nothing} ($CODE, field $f)" [ "$CODE" = "$wc" -a "$f" = "$wf" ]
}
SJ=$ROOT/scenes/sky-torus.json
OBJF=$ROOT/scenes/models/torus.obj
mp_err "multipart: a part named ../x" 400 "part:../x" -F "scene=@$SJ" -F "../x=@$OBJF"
mp_err "multipart: an absolute part name" 400 "part:/tmp/photond-pwned-mp" -F "scene=@$SJ" -F "/tmp/photond-pwned-mp=@$OBJF"
mp_err "multipart: two parts of one name" 400 "part:models/torus.obj" -F "scene=@$SJ" \
    -F "models/torus.obj=@$OBJF" -F "models/torus.obj=@$OBJF"
mp_err "multipart: no scene part" 400 "part:scene" -F "models/torus.obj=@$OBJF"
mp_err "multipart: a file the scene names is missing" 400 "scene.shapes[1].file" -F "scene=@$SJ" \
    -F "models/crate.obj=@$ROOT/scenes/models/crate.obj" -F "models/crate.png=@$ROOT/scenes/models/crate.png" \
    -F "models/sky.hdr=@$ROOT/scenes/models/sky.hdr"
head -c $((2 << 20)) /dev/zero >"$TMP/big.bin"
mp_err "multipart: over the body limit (Content-Length)" 413 null -F "scene=@$SJ" -F "big.bin=@$TMP/big.bin"
mp_err "multipart: over the body limit (chunked)" 413 null -H 'Transfer-Encoding: chunked' -F "scene=@$SJ" -F "big.bin=@$TMP/big.bin"
mp_err "multipart: mtllib leaving the bundle" 400 "part:m.obj" -F "scene=@$SJ" -F "m.obj=<-" <<<"mtllib ../../etc/x.mtl"
mp_err "multipart: no boundary" 400 "Content-Type" -H 'Content-Type: multipart/form-data' --data-binary 'x'
check "refused multipart bodies leave no upload directory and nothing outside" \
    [ -z "$(ls -A "$DATA/uploads" 2>/dev/null)" -a ! -e /tmp/photond-pwned-mp -a ! -e "$DATA/x" -a ! -e "$DATA/uploads/../x" ]

# ---- the photon key takes files by contents: other names share maps, one changed byte does not ----
if echo " $INTEGRATORS " | grep -q " photonmap "; then
    python3 - "$ROOT/scenes" "$TMP/pk" <<'PY'
import json, os, re, sys
scenes, out = sys.argv[1], sys.argv[2]
os.makedirs(out + "/a/models", exist_ok=True); os.makedirs(out + "/b/m2/t", exist_ok=True)
os.makedirs(out + "/c/models", exist_ok=True)
text = open(scenes + "/cornell-textured.json").read()
obj = open(scenes + "/models/crate.obj", "rb").read(); png = open(scenes + "/models/crate.png", "rb").read()
open(out + "/a/scene.json", "w").write(text)
open(out + "/a/models/crate.obj", "wb").write(obj); open(out + "/a/models/crate.png", "wb").write(png)
open(out + "/b/scene.json", "w").write(text.replace("models/crate.obj", "m2/box.obj").replace("models/crate.png", "m2/t/img.png"))
open(out + "/b/m2/box.obj", "wb").write(obj); open(out + "/b/m2/t/img.png", "wb").write(png)
# one byte: the first digit of the first vertex line, 0-8 -> +1 (9 -> 8)
m = re.search(rb"(?m)^v [^\n]*?([0-9])", obj)
i = m.start(1); d = obj[i]
obj2 = obj[:i] + bytes([d + 1 if d < ord("9") else d - 1]) + obj[i + 1:]
assert len(obj2) == len(obj) and sum(x != y for x, y in zip(obj, obj2)) == 1
open(out + "/c/scene.json", "w").write(text)
open(out + "/c/models/crate.obj", "wb").write(obj2); open(out + "/c/models/crate.png", "wb").write(png)
PY
    J='job={"image":{"width":16,"height":16},"render":{"integrator":"photonmap","spp":1,"seed":3,"photons":{"global":3000,"caustic":1000},"final_gather":{"rays":4}},"outputs":["exr"]}'
    declare -A FK FC
    for v in a b c; do
        case $v in b) MESH=m2/box.obj TEX=m2/t/img.png ;; *) MESH=models/crate.obj TEX=models/crate.png ;; esac
        req POST /v1/jobs -F "scene=@$TMP/pk/$v/scene.json" -F "$J" -F "$MESH=@$TMP/pk/$v/$MESH" -F "$TEX=@$TMP/pk/$v/$TEX"
        ID=$(jget "$TMP/body" 'd["id"]')
        [ "$CODE" = 202 ] || { bad "photon key by contents ($v): submit answered $CODE: $(head -c 300 "$TMP/body")"; continue; }
        wait_for "$ID" 120 done failed cancelled >/dev/null
        req GET "/v1/jobs/$ID"
        FC[$v]=$(jget "$TMP/body" 'd["stats"]["photon_cache"]')
        req GET "/v1/jobs/$ID/result.exr"
        FK[$v]=$(exr_attr "$TMP/body" photon_key)
    done
    check "the same mesh and texture under other names: the same photon key, maps shared (${FC[b]})" \
        [ -n "${FK[a]}" -a "${FK[a]}" = "${FK[b]}" -a "${FC[b]}" = hit ]
    check "one byte of the OBJ changed: another photon key, maps rebuilt (${FC[c]})" \
        [ -n "${FK[c]}" -a "${FK[a]}" != "${FK[c]}" -a "${FC[c]}" = miss ]
else
    skip "photon key by contents (integrator photonmap is not registered)"
fi

# a patch in job.json applies to the bundle's scene as to a bundled one
python3 - "$TMP" <<'PY'
import io, json, sys, tarfile
out = sys.argv[1]
src = tarfile.open(out + "/sky-torus.tar")
buf = io.BytesIO()
with tarfile.open(fileobj=buf, mode="w") as tf:
    for m in src.getmembers():
        d = src.extractfile(m).read()
        if m.name == "job.json":
            j = json.loads(d); j["patch"] = {"camera": {"fov_y_deg": -1}}; d = json.dumps(j).encode()
        ti = tarfile.TarInfo(m.name); ti.size = len(d); tf.addfile(ti, io.BytesIO(d))
open(out + "/patched.tar", "wb").write(buf.getvalue())
PY
req POST /v1/jobs -H "Content-Type: application/x-tar" --data-binary "@$TMP/patched.tar"
check "bundle with a bad patch in job.json: 400 naming patch.camera.fov_y_deg ($CODE)" \
    [ "$CODE" = 400 -a "$(jget "$TMP/body" 'd["error"]["field"]')" = patch.camera.fov_y_deg ]
check "refused bundles leave no upload directory behind" [ -z "$(ls -A "$DATA/uploads" 2>/dev/null)" ]

# ---- content-addressed assets: PUT once, jobs name them by hash, link count = users ----
sha() { sha256sum "$1" | awk '{print $1}'; }
H_TORUS=$(sha "$ROOT/scenes/models/torus.obj")
req HEAD "/v1/assets/sha256:$H_TORUS"
check "HEAD of an asset not stored: 404 ($CODE)" [ "$CODE" = 404 ]
req PUT "/v1/assets/sha256:$(printf '%064d' 0)" --data-binary "@$ROOT/scenes/models/torus.obj"
check "PUT with a hash the body does not have: 400 ($CODE)" [ "$CODE" = 400 -a "$(jget "$TMP/body" 'd["error"]["field"]')" = body ]
req PUT "/v1/assets/sha256:nothex" --data-binary "x"
check "PUT with a malformed id: 404 ($CODE)" [ "$CODE" = 404 ]
for f in torus.obj crate.obj crate.png sky.hdr; do
    req PUT "/v1/assets/sha256:$(sha "$ROOT/scenes/models/$f")" --data-binary "@$ROOT/scenes/models/$f"
    check "PUT $f: 201 created ($CODE)" [ "$CODE" = 201 ]
done
req PUT "/v1/assets/sha256:$H_TORUS" --data-binary "@$ROOT/scenes/models/torus.obj"
check "PUT of a stored asset again: 200, not created ($CODE)" [ "$CODE" = 200 -a "$(jget "$TMP/body" 'd["created"]')" = false ]
req HEAD "/v1/assets/sha256:$H_TORUS"
check "HEAD of a stored asset: 200 ($CODE)" [ "$CODE" = 200 ]
asset_job() { # asset_job OUT [path=hash overrides as python dict text]
    python3 - "$ROOT/scenes" "$1" "${2:-{\}}" <<'PY'
import hashlib, json, sys
scenes, out, over = sys.argv[1], sys.argv[2], eval(sys.argv[3])
s = json.load(open(scenes + "/sky-torus.json"))
assets = {}
for f in ("torus.obj", "crate.obj", "crate.png", "sky.hdr"):
    assets["models/" + f] = "sha256:" + hashlib.sha256(open(scenes + "/models/" + f, "rb").read()).hexdigest()
assets.update(over)
json.dump({"scene": s, "assets": assets, "image": {"width": 24, "height": 24}, "render": {"spp": 2, "seed": 5},
           "outputs": ["exr"]}, open(out, "w"))
PY
}
asset_job "$TMP/assets.json"
req POST /v1/jobs -H 'Content-Type: application/json' --data-binary "@$TMP/assets.json"
ID=$(jget "$TMP/body" 'd["id"]')
if [ "$CODE" = 202 ]; then
    st=$(wait_for "$ID" 120 done failed cancelled)
    check "JSON job naming stored assets: done ($st)" [ "$st" = done ]
    req GET "/v1/jobs/$ID/result.exr"
    cp "$TMP/body" "$TMP/assets.exr"
    check "stored-asset job == CLI render of the same files (rmse 0)" "$PHOTON" diff "$TMP/assets.exr" "$TMP/sky-torus.cli.exr" --max-rmse 0
    n=$(stat -c %h "$DATA/assets/$H_TORUS")
    check "the asset is stored once and linked by the job (link count $n)" [ "$n" = 2 ]
else
    bad "JSON job naming stored assets: submit answered $CODE: $(head -c 300 "$TMP/body")"
fi
asset_job "$TMP/assets_bad.json" "{'models/torus.obj': 'sha256:' + '1' * 64}"
req POST /v1/jobs -H 'Content-Type: application/json' --data-binary "@$TMP/assets_bad.json"
check "an asset that is not stored: 400 naming assets.models/torus.obj ($CODE)" \
    [ "$CODE" = 400 -a "$(jget "$TMP/body" 'd["error"]["field"]')" = assets.models/torus.obj ]
asset_job "$TMP/assets_esc.json" "{'../evil.obj': 'sha256:$H_TORUS'}"
req POST /v1/jobs -H 'Content-Type: application/json' --data-binary "@$TMP/assets_esc.json"
check "an asset path with ..: 400 naming assets.../evil.obj ($CODE)" \
    [ "$CODE" = 400 -a "$(jget "$TMP/body" 'd["error"]["field"]')" = assets.../evil.obj ]
check "refused asset jobs leave no upload directory behind" [ -z "$(ls -A "$DATA/uploads" 2>/dev/null)" ]

# ---- photon submit packs the scene's files and uploads only what the daemon lacks ----
mkdir -p "$TMP/cli/models"
cp "$ROOT/scenes/sky-torus.json" "$TMP/cli/"
cp "$ROOT/scenes/models/crate.obj" "$ROOT/scenes/models/crate.png" "$ROOT/scenes/models/sky.hdr" "$TMP/cli/models/"
{ cat "$ROOT/scenes/models/torus.obj"; echo "# an edit: same geometry, new bytes"; } >"$TMP/cli/models/torus.obj"
SUB=("$PHOTON" submit "$TMP/cli/sky-torus.json" --server "$BASE" --set image.width=24 --set image.height=24 --spp 2 --seed 5)
"${SUB[@]}" --dry-run >"$TMP/dry.out" 2>&1
check "submit --dry-run lists the edited torus.obj as to send, the other three as stored" \
    [ "$(grep -c '^would send  models/torus.obj' "$TMP/dry.out")" = 1 -a "$(grep -c '^stored ' "$TMP/dry.out")" = 3 ]
check "submit --dry-run sends no job" [ "$(grep -c 'POST /v1/jobs' "$TMP/dry.out")" = 1 ]
"${SUB[@]}" -o "$TMP/cli1.exr" >"$TMP/sub1.out" 2>&1
check "submit: first run uploads only the edited file ($(grep -o 'uploaded [0-9]* ([0-9]* bytes)' "$TMP/sub1.out"))" \
    grep -q "uploaded 1 (" "$TMP/sub1.out"
"${SUB[@]}" -o "$TMP/cli2.exr" >"$TMP/sub2.out" 2>&1
check "submit: a re-submission uploads nothing ($(grep -o 'uploaded [0-9]* ([0-9]* bytes)' "$TMP/sub2.out"))" \
    grep -q "uploaded 0 (0 bytes)" "$TMP/sub2.out"
check "submit: the packed job renders the CLI's pixels (rmse 0)" "$PHOTON" diff "$TMP/cli2.exr" "$TMP/sky-torus.cli.exr" --max-rmse 0

# ---- a second daemon: asset quota (507) and removal with the last job (retention) ----
kill "$PID" 2>/dev/null; wait "$PID" 2>/dev/null; PID=""
DATA=$TMP/data2
start_daemon --keep-jobs 1 --asset-grace-s 0 --asset-quota-mb 1 || { echo "$PASS passed, $((FAIL + 1)) failed"; exit 1; }
head -c 700000 /dev/urandom >"$TMP/blob1"
head -c 700000 /dev/urandom >"$TMP/blob2"
req PUT "/v1/assets/sha256:$(sha "$TMP/blob1")" --data-binary "@$TMP/blob1"
check "PUT within the quota: 201 ($CODE)" [ "$CODE" = 201 ]
req PUT "/v1/assets/sha256:$(sha "$TMP/blob2")" --data-binary "@$TMP/blob2"
check "PUT past the asset quota: 507 with a clear message ($CODE)" \
    [ "$CODE" = 507 -a "$(jget "$TMP/body" 'd["error"]["code"]')" = insufficient_storage ]
grep -q "quota" "$TMP/body" || bad "the 507 message does not mention the quota: $(head -c 200 "$TMP/body")"
req PUT "/v1/assets/sha256:$H_TORUS" --data-binary "@$ROOT/scenes/models/torus.obj"
# blob1 is used by no job: with a grace of 0 the next sweep removes it; torus.obj is used by job 1
post_job "{\"scene\":$(python3 -c 'import json,sys; s=json.load(open(sys.argv[1])); s["image"]={"width":8,"height":8}; s["shapes"].append({"type":"mesh","file":"models/torus.obj","material":next(iter(s["materials"])),"transform":{"scale":50,"translate":[278,200,278]}}); print(json.dumps(s))' "$ROOT/scenes/cornell-empty.json"),\"assets\":{\"models/torus.obj\":\"sha256:$H_TORUS\"},\"render\":{\"spp\":1}}"
J1=$ID
[ "$CODE" = 202 ] || echo "  job 1: $CODE $(head -c 300 "$TMP/body")"
wait_for "$J1" 60 done failed cancelled >/dev/null
check "job 1 links torus.obj (link count $(stat -c %h "$DATA/assets/$H_TORUS" 2>/dev/null))" [ "$(stat -c %h "$DATA/assets/$H_TORUS" 2>/dev/null)" -ge 2 ]
post_job '{"scene_name":"cornell-empty","image":{"width":8,"height":8},"render":{"spp":1}}'
J2=$ID
wait_for "$J2" 60 done failed cancelled >/dev/null
for _ in $(seq 1 50); do [ -d "$DATA/jobs/$J1" ] || break; sleep 0.1; done
check "retention (--keep-jobs 1) removed job 1" [ ! -d "$DATA/jobs/$J1" ]
# the sweep follows the job directory's removal (jobs.c: after remove_job_dir, also when a
# reference held the job until its last pm_jobs_put), so the HEAD may see it a moment later
for _ in $(seq 1 50); do req HEAD "/v1/assets/sha256:$H_TORUS"; [ "$CODE" = 404 ] && break; sleep 0.1; done
check "the asset went with the last job that used it (HEAD: $CODE)" [ "$CODE" = 404 ]
req HEAD "/v1/assets/sha256:$(sha "$TMP/blob1")"
check "an asset no job used is swept too (grace 0; HEAD: $CODE)" [ "$CODE" = 404 ]

# ---- a third daemon: partial uploads of a crash are removed at start-up; the per-file limit ----
kill "$PID" 2>/dev/null; wait "$PID" 2>/dev/null; PID=""
DATA=$TMP/data3
mkdir -p "$DATA/uploads/bundle-Crash1/models" "$DATA/uploads/bundle-Crash2"
head -c 5000 "$ROOT/scenes/models/torus.obj" >"$DATA/uploads/bundle-Crash1/models/torus.obj"
echo '{"camera":' >"$DATA/uploads/bundle-Crash2/scene.json"
start_daemon --max-body-mb 4 --max-asset-mb 1 || { echo "$PASS passed, $((FAIL + 1)) failed"; exit 1; }
check "start-up removed the partial uploads a crash left in DATA_DIR/uploads/" [ -z "$(ls -A "$DATA/uploads" 2>/dev/null)" ]
check "start-up logged the removal" grep -q "uploads: removed 2 partial uploads" "$TMP/daemon.log"
head -c 1500000 /dev/urandom >"$TMP/blob3"
req PUT "/v1/assets/sha256:$(sha "$TMP/blob3")" --data-binary "@$TMP/blob3"
check "PUT of an asset over --max-asset-mb 1: 413 naming the limit ($CODE)" \
    [ "$CODE" = 413 ] && grep -q -- "--max-asset-mb" "$TMP/body"
req PUT "/v1/assets/sha256:$(sha "$TMP/blob3")" -H 'Transfer-Encoding: chunked' --data-binary "@$TMP/blob3"
check "chunked PUT over --max-asset-mb: 413 ($CODE)" [ "$CODE" = 413 ] && grep -q -- "--max-asset-mb" "$TMP/body"
mp_err "multipart part over --max-asset-mb (body within --max-body-mb)" 413 "part:big.bin" -F "scene=@$SJ" -F "big.bin=@$TMP/blob3"
grep -q -- "--max-asset-mb" "$TMP/body" || bad "the part 413 does not name --max-asset-mb: $(head -c 200 "$TMP/body")"
python3 - "$TMP/blob3" "$TMP/big.tar" "$SJ" <<'PY'
import io, sys, tarfile
buf = io.BytesIO()
with tarfile.open(fileobj=buf, mode="w") as tf:
    for n, d in (("scene.json", open(sys.argv[3], "rb").read()), ("big.bin", open(sys.argv[1], "rb").read())):
        ti = tarfile.TarInfo(n); ti.size = len(d); tf.addfile(ti, io.BytesIO(d))
open(sys.argv[2], "wb").write(buf.getvalue())
PY
req POST /v1/jobs -H 'Content-Type: application/x-tar' --data-binary "@$TMP/big.tar"
check "bundle entry over --max-asset-mb: 413 naming bundle:big.bin ($CODE)" \
    [ "$CODE" = 413 -a "$(jget "$TMP/body" 'd["error"]["field"]')" = bundle:big.bin ]
check "refused over-size uploads leave nothing in DATA_DIR/uploads/" [ -z "$(ls -A "$DATA/uploads" 2>/dev/null)" ]

kill "$PID" 2>/dev/null; wait "$PID" 2>/dev/null; PID=""
summary
