#!/usr/bin/env python3
"""hostile.py — the table of hostile requests of issue 9, sent over raw sockets to a running
photond (started by test_hostile.sh). Each row: a request (method, path, headers, body), the
expected HTTP status and a substring of the error message or field (or None). After the table
the daemon must still answer /v1/health. Prints one line per row and "N passed, M failed" last.

  hostile.py HOST PORT SCENES_DIR [--table OUT.md] [--data DATA_DIR]
"""
import json
import socket
import sys
import time

HOST, PORT = sys.argv[1], int(sys.argv[2])
SCENES = sys.argv[3]
TABLE = sys.argv[sys.argv.index("--table") + 1] if "--table" in sys.argv else None
DATA = sys.argv[sys.argv.index("--data") + 1] if "--data" in sys.argv else None


def raw(data, timeout=10.0, send_delay=None, read_limit=1 << 20):
    """Send bytes, read the answer until the connection closes or the body is complete.
    Returns (status or None, headers dict, body bytes, seconds)."""
    t0 = time.time()
    s = socket.create_connection((HOST, PORT), timeout=timeout)
    s.settimeout(timeout)
    try:
        try:
            s.sendall(data)
        except (BrokenPipeError, ConnectionResetError):
            pass  # the server may answer and close before it has read everything
        buf = b""
        while True:
            try:
                chunk = s.recv(65536)
            except (ConnectionResetError, socket.timeout):
                break
            if not chunk:
                break
            buf += chunk
            if b"\r\n\r\n" in buf:
                head, _, body = buf.partition(b"\r\n\r\n")
                hdrs = parse_headers(head)
                cl = hdrs.get("content-length")
                if cl is not None and len(body) >= int(cl):
                    break
            if len(buf) > read_limit:
                break
    finally:
        s.close()
    if not buf.startswith(b"HTTP/"):
        return None, {}, buf, time.time() - t0
    head, _, body = buf.partition(b"\r\n\r\n")
    hdrs = parse_headers(head)
    status = int(head.split(b" ", 2)[1])
    return status, hdrs, body, time.time() - t0


def parse_headers(head):
    h = {}
    for line in head.split(b"\r\n")[1:]:
        k, _, v = line.partition(b":")
        h[k.strip().lower().decode("latin-1")] = v.strip().decode("latin-1")
    return h


def request(method, path, body=None, headers=None, ctype="application/json", content_length=None):
    headers = dict(headers or {})
    if isinstance(body, str):
        body = body.encode("utf-8", "surrogatepass")
    lines = ["%s %s HTTP/1.1" % (method, path), "Host: %s:%d" % (HOST, PORT), "Connection: close"]
    if body is not None and ctype:
        lines.append("Content-Type: " + ctype)
    if content_length is not None:
        lines.append("Content-Length: %s" % content_length)
    elif body is not None:
        lines.append("Content-Length: %d" % len(body))
    for k, v in headers.items():
        lines.append("%s: %s" % (k, v))
    return ("\r\n".join(lines) + "\r\n\r\n").encode("latin-1") + (body or b"")


def scene(name="cornell-empty"):
    return json.load(open("%s/%s.json" % (SCENES, name)))


def inline(mod, name="cornell-empty", **extra):
    s = scene(name)
    s["image"] = {"width": 8, "height": 8}
    mod(s)
    req = {"scene": s}
    req.update(extra)
    return json.dumps(req)


def setp(path, value):
    """A modifier that sets a dotted path in the scene."""
    def m(s):
        o = s
        parts = path.split(".")
        for p in parts[:-1]:
            o = o[int(p)] if isinstance(o, list) else o.setdefault(p, {})
        last = parts[-1]
        if isinstance(o, list):
            o[int(last)] = value
        else:
            o[last] = value
    return m


def job(**kw):
    d = {"scene_name": "cornell-empty", "image": {"width": 8, "height": 8}, "render": {"spp": 1}}
    for k, v in kw.items():
        if v is None:
            d.pop(k, None)
        elif isinstance(v, dict) and isinstance(d.get(k), dict):
            d[k] = dict(d[k], **v)
        else:
            d[k] = v
    return json.dumps(d)


J = lambda body, **kw: request("POST", "/v1/jobs", body, **kw)

ROWS = []


def row(name, data, status, needle=None, **kw):
    ROWS.append((name, data, status, needle, kw))


# ---- JSON syntax
row("empty body", J(""), 400, "not valid JSON")
row("whitespace only", J("   \n "), 400, "not valid JSON")
row("trailing garbage", J('{"scene_name":"cornell-empty"} xyz'), 400, "end of file expected")
row("two documents", J('{"scene_name":"cornell-empty"}{"scene_name":"cornell-empty"}'), 400, "not valid JSON")
row("invalid UTF-8 in a string", J(b'{"scene_name":"corn\xff\xfeell"}'), 400, "unable to decode byte 0xff")
row("overlong UTF-8 (0xC0 0xAF)", J(b'{"scene_name":"\xc0\xaf"}'), 400, "unable to decode byte 0xc0")
row("lone surrogate \\ud800", J('{"scene_name":"\\ud800"}'), 400, "invalid Unicode")
row("\\u0000 in a string", J('{"scene_name":"cornell\\u0000-empty"}'), 400, "\\u0000")
row("\\u0000 in a key", J('{"scene\\u0000_name":"cornell-empty"}'), 400, "\\u0000")
row("NaN literal", J('{"scene_name":"cornell-empty","render":{"spp":NaN}}'), 400, "not valid JSON")
row("Infinity literal", J('{"scene_name":"cornell-empty","render":{"spp":Infinity}}'), 400, "not valid JSON")
row("-Infinity literal", J('{"scene_name":"cornell-empty","priority":-Infinity}'), 400, "not valid JSON")
row("1e999 (overflow)", J('{"scene_name":"cornell-empty","render":{"photons":{"max_radius":1e999}}}'), 400, "overflow")
row("1e-999 as a quad edge (parsed as 0)", J(inline(setp("shapes.0.edge1", [0, 0, "E"])).replace('"E"', "1e-999")),
    400, "zero area")
row("1e-999 as fov_y_deg (parsed as 0)", J(inline(setp("camera.fov_y_deg", "E")).replace('"E"', "1e-999")),
    400, "camera.fov_y_deg")
row("1e-999 as lookup radius", J('{"scene_name":"cornell-empty","render":{"photons":{"max_radius":1e-999}}}'),
    400, "render.photons.max_radius")
row("1e-50 as lookup radius (0 as a float)", J('{"scene_name":"cornell-empty","render":{"photons":{"max_radius":1e-50}}}'),
    400, "render.photons.max_radius")
row("duplicate keys", J('{"scene_name":"cornell-empty","scene_name":"cornell-diffuse"}'), 400, "duplicate")
row("duplicate keys in render", J('{"scene_name":"cornell-empty","render":{"spp":1,"spp":2}}'), 400, "duplicate")
row("nesting 100k deep", J('{"scene_name":"cornell-empty","x":' + "[" * 100000 + "]" * 100000 + "}"), 400,
    "depth")
row("nesting 100 deep inside the scene", J('{"scene":{"description":' + "[" * 100 + "]" * 100 + "}}"), 413,
    "nesting is deeper than 64 levels")
row("a JSON array as the body", J("[]"), 400, "JSON object")
row("a JSON string as the body", J('"cornell-empty"'), 400, None)
row("UTF-8 BOM before the body", J(b'\xef\xbb\xbf{"scene_name":"cornell-empty"}'), 400, "not valid JSON")
# ---- HTTP framing and limits
row("huge Content-Length (1e12), no body", J(None, content_length=10 ** 12, headers={"Content-Type": "application/json"}),
    413, "exceeds the limit")
row("Content-Length beyond 2^64 (MHD answers)", J(None, content_length="99999999999999999999999",
                                                 headers={"Content-Type": "application/json"}), 413, None)
row("negative Content-Length", J(None, content_length="-5"), 400, None, any_4xx=True)
row("Content-Length shorter than the body (lying)", J('{"scene_name":"cornell-empty"}', content_length=5), 400,
    "not valid JSON")
row("16 KB URL", request("GET", "/v1/jobs/" + "a" * 16384), 414, "URL")
row("16 KB query string", request("GET", "/v1/jobs?limit=1&x=" + "a" * 16384), 414, "URL")
row("1 MB header", request("GET", "/v1/health", headers={"X-Big": "b" * (1 << 20)}), 431, None)
row("10,000 small headers", b"GET /v1/health HTTP/1.1\r\nHost: x\r\n" + b"".join(b"X-%d: y\r\n" % i for i in range(10000)) + b"\r\n",
    431, None)
row("header line without a colon", b"GET /v1/health HTTP/1.1\r\nHost: x\r\nbogus header line\r\n\r\n", 400, None)
row("no Host header (HTTP/1.1)", b"GET /v1/health HTTP/1.1\r\nConnection: close\r\n\r\n", 400, None)
row("Content-Type text/plain", J('{"scene_name":"cornell-empty"}', ctype="text/plain"), 415, "must be JSON")
row("no Content-Type", J('{"scene_name":"cornell-empty"}', ctype=None), 415, "must be JSON")
row("unknown method", request("BREW", "/v1/jobs"), 405, None, any_4xx=True)
row("path traversal in the URL", request("GET", "/v1/jobs/../../etc/passwd"), 404, None)
row("job id of 300 characters", request("GET", "/v1/jobs/" + "x" * 300), 404, "no such job")
row("limit=-1", request("GET", "/v1/jobs?limit=-1"), 400, "limit")
row("wait=NaN", request("GET", "/v1/jobs/none?wait=NaN"), 404, None)
# ---- request keys and types
row("misspelled top-level key", J('{"scene_nmae":"cornell-empty"}'), 400, "scene_nmae")
row("misspelled render key", J(job(render={"sp": 4})), 400, "render.sp")
row("misspelled nested key", J(job(render={"photons": {"globl": 10}})), 400, "render.photons.globl")
row("both scene and scene_name", J(inline(lambda s: None, scene_name="cornell-empty")), 400, "exactly one")
row("neither scene nor scene_name", J('{"render":{"spp":1}}'), 400, "exactly one")
row("scene_name with ../", J('{"scene_name":"../scenes/cornell-empty"}'), 400, "no bundled scene")
row("scene_name absolute", J('{"scene_name":"/etc/passwd"}'), 400, "no bundled scene")
row("scene_name a number", J('{"scene_name":5}'), 400, "must be a string")
row("spp as a string", J(job(render={"spp": "16"})), 400, "render.spp")
row("spp 2.5", J(job(render={"spp": 2.5})), 400, "render.spp")
row("spp 0", J(job(render={"spp": 0})), 400, "render.spp")
row("spp 2^21", J(job(render={"spp": 1 << 21})), 400, "render.spp")
row("seed -1", J(job(render={"seed": -1})), 400, "render.seed")
row("seed 2^64", J(job(render={"seed": 18446744073709551616})), 400, None)
row("boolean as 0/1", J(job(render={"adaptive": {"enabled": 1}})), 400, "render.adaptive.enabled")
row("unknown integrator", J(job(render={"integrator": "nope"})), 400, "render.integrator")
row("priority out of range", J(job(priority=1000000)), 400, "priority")
row("outputs empty", J(job(outputs=[])), 400, "outputs")
row("outputs duplicated", J(job(outputs=["exr", "exr"])), 400, "outputs[1]")
row("outputs unknown", J(job(outputs=["gif"])), 400, "outputs[0]")
# ---- scene content
row("zero lights", J(inline(setp("lights", []))), 400, "scene.lights")
row("camera look_at == position", J(inline(setp("camera.look_at", [278, 273, -800]))), 400, "scene.camera.look_at")
row("camera up parallel to the view", J(inline(setp("camera.up", [0, 0, 1]))), 400, "scene.camera.up")
row("camera up zero", J(inline(setp("camera.up", [0, 0, 0]))), 400, "scene.camera.up")
row("fov 180", J(inline(setp("camera.fov_y_deg", 180))), 400, "scene.camera.fov_y_deg")
row("singular transform (scale 0)", J(inline(lambda s: s["shapes"][0].update(transform={"scale": 0}))), 400,
    "scale")
row("singular transform (scale [1,0,1])", J(inline(lambda s: s["shapes"][0].update(transform={"scale": [1, 0, 1]}))),
    400, "scale")
row("singular transform (scale 1e-999)", J(inline(lambda s: s["shapes"][0].update(transform={"scale": "E"})).replace(
    '"E"', "1e-999")), 400, "scale")
row("zero-area quad", J(inline(setp("shapes.0.edge1", [0, 0, 0]))), 400, "zero area")
row("zero-area area light", J(inline(lambda s: s["lights"][0]["shape"].update(edge1=[0, 0, 0]))), 400, "lights[0]")
row("negative radiance", J(inline(lambda s: s["lights"][0].update(radiance=[-1, 1, 1]))), 400, "radiance")
row("albedo 1.5", J(inline(lambda s: s["materials"][next(iter(s["materials"]))].update(albedo=[1.5, 1, 1]))), 400,
    "albedo")
row("unknown material reference", J(inline(lambda s: s["shapes"][0].update(material="nope"))), 400, "unknown material")
row("mesh in an inline scene", J(inline(lambda s: s["shapes"].append(
    {"type": "mesh", "file": "x.obj", "material": s["shapes"][0]["material"]}))), 400, "scene.shapes")
row("resolution 0", J(job(image={"width": 0, "height": 8})), 400, "image.width")
row("resolution 10^6 x 10^6", J(job(image={"width": 10 ** 6, "height": 10 ** 6})), 400, "image.width", any_of=(400, 413))
row("resolution 16384 x 16384 (pixel limit)", J(job(image={"width": 16384, "height": 16384})), 413, None,
    any_of=(400, 413))
row("memory estimate over the budget", J(job(image={"width": 8000, "height": 8000}, render={"integrator": "path"})),
    413, "estimated memory")
row("10^12 photons", J(job(render={"integrator": "photonmap", "photons": {"global": 10 ** 12}})), 400,
    "render.photons.global", any_of=(400, 413))
row("2^53 photons", J(job(render={"integrator": "photonmap", "photons": {"global": 2 ** 53}})), 400,
    "render.photons.global", any_of=(400, 413))
row("photon memory over the budget (2e8 each map)", J(job(render={"integrator": "photonmap",
                                                               "photons": {"global": 200000000, "caustic": 200000000}})),
    413, "estimated memory")
row("lookup radius 0", J(job(render={"photons": {"max_radius": 0}})), 400, "render.photons.max_radius")
row("lookup radius larger than the scene (accepted)", J(job(render={"integrator": "photonmap",
                                                                 "photons": {"global": 500, "caustic": 100,
                                                                             "max_radius": 1e9}})), 202, None)
row("estimate 0", J(job(render={"photons": {"estimate": 0}})), 400, "render.photons.estimate")
row("region outside the image", J(job(render={"region": {"x0": 4, "x1": 100}})), 400, "render.region")
row("SPPM alpha outside (0,1)", None, None, None, skip="sppm is not an integrator yet (alpha cannot be sent)")
# ---- bundled scenes whose meshes lie or escape (left out of the catalog at start-up)
for nm in ("lie-ply", "lie-stl", "lie-obj", "escape-dotdot", "escape-abs", "escape-link"):
    row("bundled scene %s is refused" % nm, J('{"scene_name":"%s"}' % nm), 400, "no bundled scene")


# ---- scene bundles (tar / tar.gz / zip bodies, issue 18): each refused with the entry named
import io
import tarfile
import zipfile


def bscene(mesh=None, **extra):
    s = scene()
    s["image"] = {"width": 8, "height": 8}
    if mesh:
        s["shapes"].append({"type": "mesh", "file": mesh, "material": next(iter(s["materials"]))})
    s.update(extra)
    return json.dumps(s).encode()


OBJ = b"v 100 0 100\nv 200 0 100\nv 150 100 100\nf 1 2 3\n"


def tarb(entries, gz=False, fmt=tarfile.GNU_FORMAT):
    """entries: (name, bytes) for a file, or (name, dict of TarInfo attributes)."""
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w:gz" if gz else "w", format=fmt, encoding="utf-8",
                      errors="surrogateescape") as tf:
        for name, data in entries:
            ti = tarfile.TarInfo(name)
            if isinstance(data, dict):
                for k, v in data.items():
                    setattr(ti, k, v)
                tf.addfile(ti)
            else:
                ti.size = len(data)
                tf.addfile(ti, io.BytesIO(data))
    return buf.getvalue()


def zipb(entries):
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, data in entries:
            zf.writestr(name, data)
    return buf.getvalue()


def lying_size():
    """A tar whose first header claims 4096 bytes of data (checksum recomputed) that are not there."""
    b = bytearray(tarb([("scene.json", bscene())]))
    b[124:136] = b"%011o\0" % 4096
    b[148:156] = b" " * 8
    b[148:156] = b"%06o\0 " % sum(b[0:512])
    return bytes(b[:512 + 1024])


def many_entries(n):
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w:gz") as tf:
        for i in range(n):
            ti = tarfile.TarInfo("%x" % i)
            tf.addfile(ti, io.BytesIO(b""))
    return buf.getvalue()


TAR = lambda data, **kw: request("POST", "/v1/jobs", data, ctype="application/x-tar", **kw)
GZ = lambda data: request("POST", "/v1/jobs", data, ctype="application/gzip")
ZIP = lambda data: request("POST", "/v1/jobs", data, ctype="application/zip")
S = ("scene.json", bscene())
row("bundle: ../ entry name", TAR(tarb([S, ("../pwned-dotdot", b"x")])), 400, "bundle:../pwned-dotdot")
row("bundle: nested ../ entry name", TAR(tarb([S, ("models/../../pwned-dotdot2", b"x")])), 400, "\"..\" component")
row("bundle: absolute entry name", TAR(tarb([S, ("/tmp/photond-pwned-abs", b"x")])), 400, "bundle:/tmp/photond-pwned-abs")
row("bundle: symbolic link", TAR(tarb([S, ("models/link.obj", {"type": tarfile.SYMTYPE, "linkname": "/etc/passwd"})])),
    400, "symbolic links")
row("bundle: symlink then a file through it", TAR(tarb([S, ("d", {"type": tarfile.SYMTYPE, "linkname": "/tmp"}),
                                                        ("d/photond-pwned-link", b"x")])), 400, "bundle:d")
row("bundle: hard link", TAR(tarb([S, ("hard.obj", {"type": tarfile.LNKTYPE, "linkname": "scene.json"})])), 400,
    "hard links")
row("bundle: character device", TAR(tarb([S, ("dev", {"type": tarfile.CHRTYPE, "devmajor": 1, "devminor": 3})])), 400,
    "character device")
row("bundle: FIFO", TAR(tarb([S, ("fifo", {"type": tarfile.FIFOTYPE})])), 400, "FIFO")
row("bundle: duplicate names", TAR(tarb([S, ("m.obj", OBJ), ("m.obj", OBJ)])), 400, "duplicate name")
row("bundle: an entry the scene does not name (ignored)", TAR(tarb([S, ("notes.txt", b"hello")])), 202, None)
row("bundle: scene path to a missing file", TAR(tarb([("scene.json", bscene("models/missing.obj"))])), 400,
    "scene.shapes[")
row("bundle: scene path leaving the bundle", TAR(tarb([("scene.json", bscene("../../../etc/passwd"))])), 400,
    "must not contain")
row("bundle: OBJ mtllib leaving the bundle", TAR(tarb([("scene.json", bscene("m.obj")),
                                                       ("m.obj", b"mtllib ../../secret.mtl\n" + OBJ)])), 400, "mtllib")
row("bundle: MTL texture leaving the bundle", TAR(tarb([("scene.json", bscene("m.obj")), ("m.obj", b"mtllib m.mtl\n" + OBJ),
                                                        ("m.mtl", b"newmtl a\nmap_Kd /etc/passwd\n")])), 400, "map_Kd")
row("bundle: decompression bomb (64 MB of zeros)", GZ(tarb([S, ("bomb.bin", bytes(64 << 20))], gz=True)), 413,
    "decompression bomb")
row("bundle: 100,000 tiny entries", GZ(many_entries(100000)), 413, None, any_of=(413,))
row("bundle: nested 40 directories deep", TAR(tarb([S, ("/".join(["d"] * 40) + "/f", b"x")])), 400, "nested deeper")
row("bundle: non-UTF-8 entry name", TAR(tarb([S, ("bad\udcff\udcfe.obj", b"x")])), 400, "not UTF-8")
row("bundle: header lies about the size", TAR(lying_size()), 400, "truncated")
row("bundle: truncated archive", TAR(tarb([S, ("m.obj", OBJ * 200)])[:1500]), 400, "truncated")
row("bundle: over the per-job body limit", TAR(tarb([S, ("big.bin", b"\x01" * (2 << 20))])), 413, "exceeds the limit")
row("bundle: not an archive", TAR(b"hello, this is not a tar file" * 40), 400, "not a tar or zip")
row("bundle: no scene.json", TAR(tarb([("m.obj", OBJ)])), 400, "bundle:scene.json")
row("bundle: job.json with a scene_name", TAR(tarb([S, ("job.json", b'{"scene_name":"cornell-empty"}')])), 400,
    "bundle:job.json")
row("bundle: zip with a ../ entry", ZIP(zipb([S, ("../pwned-zip", b"x")])), 400, "bundle:../pwned-zip")
row("bundle: zip with an absolute entry", ZIP(zipb([S, ("/tmp/photond-pwned-zip", b"x")])), 400, "absolute name")
row("bundle: zip with a mesh (accepted)", ZIP(zipb([("scene.json", bscene("models/m.obj")), ("models/m.obj", OBJ)])),
    202, None)

# ---- multipart/form-data bodies (curl -F, issue 18): the same name checks and limits, "part:NAME"


def mpb(parts, boundary="photondXbound", close=True):
    """parts: (name, bytes[, filename]); names may be str with surrogates (non-UTF-8 bytes)."""
    out = b""
    for p in parts:
        name, data = p[0], p[1]
        nb = name.encode("utf-8", "surrogateescape") if isinstance(name, str) else name
        fn = b'; filename="%s"' % p[2].encode() if len(p) > 2 else b""
        out += b"--%s\r\nContent-Disposition: form-data; name=\"%s\"%s\r\n\r\n%s\r\n" % (
            boundary.encode(), nb, fn, data)
    if close:
        out += b"--%s--\r\n" % boundary.encode()
    return out


MP = lambda data, **kw: request("POST", "/v1/jobs", data, ctype="multipart/form-data; boundary=photondXbound", **kw)
SP = ("scene", bscene(), "scene.json")
row("multipart: ../ part name", MP(mpb([SP, ("../pwned-mp-dotdot", b"x", "x")])), 400, "part:../pwned-mp-dotdot")
row("multipart: absolute part name", MP(mpb([SP, ("/tmp/photond-pwned-mp", b"x")])), 400, "part:/tmp/photond-pwned-mp")
row("multipart: duplicate part names", MP(mpb([SP, ("m.obj", OBJ), ("m.obj", OBJ)])), 400, "duplicate name")
row("multipart: two scene parts", MP(mpb([SP, SP])), 400, "part:scene.json")
row("multipart: no scene part", MP(mpb([("m.obj", OBJ)])), 400, "part:scene")
row("multipart: a part the scene does not name (ignored)", MP(mpb([SP, ("notes.txt", b"hello")])), 202, None)
row("multipart: scene path to a missing part", MP(mpb([("scene", bscene("models/missing.obj"))])), 400,
    "scene.shapes")
row("multipart: OBJ mtllib leaving the bundle", MP(mpb([("scene", bscene("m.obj")),
                                                        ("m.obj", b"mtllib /etc/passwd\n" + OBJ)])), 400, "part:m.obj")
row("multipart: nested 40 directories deep", MP(mpb([SP, ("/".join(["d"] * 40) + "/f", b"x")])), 400, "nested deeper")
row("multipart: non-UTF-8 part name", MP(mpb([SP, ("bad\udcff\udcfe.obj", b"x")])), 400, "not UTF-8")
row("multipart: empty part name", MP(mpb([SP, ("", b"x")])), 400, "empty name")
row("multipart: truncated (no closing boundary)", MP(mpb([SP, ("m.obj", OBJ)], close=False)), 400, "truncated")
row("multipart: over the per-job body limit", MP(mpb([SP, ("big.bin", b"\x01" * (2 << 20))])), 413, "exceeds the limit")
row("multipart: no boundary", request("POST", "/v1/jobs", b"x" * 10, ctype="multipart/form-data"), 400, "boundary")


def check_sppm():
    """If an sppm integrator exists, test alpha outside (0,1) instead of skipping."""
    st, h, b, _ = raw(request("GET", "/v1/health"))
    try:
        ints = json.loads(b)["integrators"]
    except (ValueError, KeyError):
        ints = []
    return "sppm" in ints


def main():
    passed = failed = skipped = 0
    lines = []
    if check_sppm():
        for i, r in enumerate(ROWS):
            if r[0].startswith("SPPM"):
                ROWS[i] = ("SPPM alpha 1.5", J(job(render={"integrator": "sppm", "sppm": {"alpha": 1.5}})), 400,
                           "render.sppm", {})
        ROWS.append(("SPPM alpha 0", J(job(render={"integrator": "sppm", "sppm": {"alpha": 0}})), 400, "render.sppm", {}))
    for name, data, want, needle, kw in ROWS:
        if kw.get("skip"):
            skipped += 1
            print("SKIP %s: %s" % (name, kw["skip"]))
            lines.append((name, "-", "-", "skipped: " + kw["skip"]))
            continue
        try:
            st, hdrs, body, secs = raw(data, timeout=15)
        except OSError as e:
            st, hdrs, body, secs = None, {}, str(e).encode(), 0
        msg = ""
        try:
            e = json.loads(body)["error"]
            msg = "%s (field %s)" % (e.get("message"), e.get("field")) if e else "(no error)"
        except (ValueError, KeyError, TypeError, AttributeError):
            msg = body[:120].decode("latin-1", "replace").replace("\n", " ")
        ok_status = st == want or (kw.get("any_of") and st in kw["any_of"]) or (
            kw.get("any_4xx") and st is not None and 400 <= st < 500)
        ok_msg = needle is None or needle in msg
        ok = ok_status and ok_msg
        if ok:
            passed += 1
        else:
            failed += 1
        print("%s %s: %s %s [%.2fs]" % ("ok  " if ok else "FAIL", name, st, msg[:160], secs))
        lines.append((name, want if not kw.get("any_of") else "/".join(map(str, kw["any_of"])), st, msg[:140]))
        sys.stdout.flush()
    # nothing of a refused bundle is left, inside or outside the data dir
    import glob
    import os
    strays = [p for p in ("/tmp/photond-pwned-abs", "/tmp/photond-pwned-link", "/tmp/photond-pwned-zip",
                          "/tmp/photond-pwned-mp") if os.path.exists(p)]
    if DATA:
        strays += glob.glob(DATA + "/**/pwned*", recursive=True) + glob.glob(DATA + "/../pwned*")
        strays += glob.glob(DATA + "/uploads/*")
    if strays:
        failed += 1
        print("FAIL refused bundles left files behind: %s" % strays[:5])
    else:
        passed += 1
        print("ok   refused bundles left nothing behind (no stray files, the uploads dir is empty)")
    st, _, _, _ = raw(request("GET", "/v1/health"))
    if st == 200:
        passed += 1
        print("ok   the daemon still answers /v1/health after %d hostile requests" % len(ROWS))
    else:
        failed += 1
        print("FAIL the daemon does not answer /v1/health after the table (%s)" % st)
    if TABLE:
        with open(TABLE, "w") as f:
            f.write("| request | expected | got | message |\n|---|---|---|---|\n")
            for n, w, g, m in lines:
                f.write("| %s | %s | %s | %s |\n" % (n.replace("|", "/"), w, g, m.replace("|", "/")))
    print("hostile: %d passed, %d failed, %d skipped" % (passed, failed, skipped))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
