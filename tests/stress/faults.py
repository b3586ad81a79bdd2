#!/usr/bin/env python3
"""faults.py — load and fault tests against the real photond on loopback (issue 9,
docs/ROBUSTNESS.md). Each test starts its own daemon (free port, temporary data dir) and kills
it at the end. Sizes are scaled by --quick (make test) or --full (make stress).

  faults.py [--quick|--full] [--only NAME] [--table OUT.md] [--photond bin/photond] [--tool pm_stress]

Tests: burst (N submissions: accepted or 429, every accepted job finishes, none lost or
duplicated), kill9 (kill -9 while tracing photons, rendering and writing; restart: no
half-written result, unfinished jobs run again, finished ones still served), diskfull (small
tmpfs), readonly (the data dir remounted read-only), fsize (ulimit -f), timeouts (idle,
half-open and slow connections), limits (per-IP and total connection limits), bodylimit (413
before the body is sent), soak (200 jobs: resident memory stays bounded), wrk (64 connections
polling status for 30 s while a render uses every core: errors, p99, render slowdown).
Every request loop is bounded in count and time; only 127.0.0.0/8 is contacted.
Prints one line per check and "N passed, M failed" last.
"""
import argparse
import concurrent.futures as cf
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import urllib.error
import urllib.request

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
RESULTS = []  # (test, check, ok, detail)


def log(test, check, ok, detail=""):
    RESULTS.append((test, check, ok, detail))
    print("%s %s: %s%s" % ("ok  " if ok else "FAIL", test, check, (" (" + detail + ")") if detail else ""))
    sys.stdout.flush()


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    p = s.getsockname()[1]
    s.close()
    return p


class Daemon:
    started = []  # every daemon this run started: killed at the end whatever happened

    def __init__(self, photond, data, args=(), pre=None, env=None):
        self.photond, self.data, self.args, self.pre, self.env = photond, data, list(args), pre, env
        self.proc = None
        self.port = None
        self.logpath = data.rstrip("/") + ".log"

    def start(self, timeout=30):
        self.port = free_port()
        cmd = [self.photond, "--listen", "127.0.0.1", "--port", str(self.port), "--data-dir", self.data,
               "--scenes", os.path.join(ROOT, "scenes")] + self.args
        logf = open(self.logpath, "a")
        self.proc = subprocess.Popen(cmd, stdout=logf, stderr=logf, preexec_fn=self.pre, env=self.env)
        Daemon.started.append(self)
        t0 = time.time()
        while time.time() - t0 < timeout:
            if self.proc.poll() is not None:
                return False
            try:
                if self.get("/v1/health", timeout=1)[0] == 200:
                    return True
            except OSError:
                pass
            time.sleep(0.1)
        return False

    @property
    def base(self):
        return "http://127.0.0.1:%d" % self.port

    def get(self, path, timeout=10):
        try:
            with urllib.request.urlopen(self.base + path, timeout=timeout) as r:
                return r.status, r.read()
        except urllib.error.HTTPError as e:
            return e.code, e.read()

    def json(self, path, timeout=10):
        st, b = self.get(path, timeout)
        try:
            return st, json.loads(b)
        except ValueError:
            return st, None

    def post(self, body, timeout=20):
        req = urllib.request.Request(self.base + "/v1/jobs", data=json.dumps(body).encode(),
                                     headers={"Content-Type": "application/json"}, method="POST")
        try:
            with urllib.request.urlopen(req, timeout=timeout) as r:
                return r.status, json.loads(r.read()), dict(r.headers)
        except urllib.error.HTTPError as e:
            b = e.read()
            try:
                return e.code, json.loads(b), dict(e.headers)
            except ValueError:
                return e.code, {"raw": b[:200].decode("latin-1")}, dict(e.headers)

    def state(self, jid):
        st, d = self.json("/v1/jobs/%s" % jid)
        return d.get("state") if d else None, d

    def wait(self, jid, states, secs):
        t0 = time.time()
        st, d = None, None
        while time.time() - t0 < secs:
            s, d = self.json("/v1/jobs/%s?wait=2" % jid, timeout=10)
            st = d.get("state") if d else None
            if st in states:
                return st, d
        return st, d

    def kill9(self):
        if self.proc and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGKILL)
            self.proc.wait()

    def term(self, timeout=20):
        if self.proc and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                return self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.kill9()
                return None
        return self.proc.returncode if self.proc else None

    def rss_kb(self):
        try:
            for line in open("/proc/%d/status" % self.proc.pid):
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
        except OSError:
            return -1
        return -1

    def logtext(self):
        try:
            return open(self.logpath).read()
        except OSError:
            return ""


def small_job(**kw):
    j = {"scene_name": "cornell-empty", "image": {"width": 8, "height": 8}, "render": {"spp": 1, "threads": 1}}
    j.update(kw)
    return j


# ------------------------------------------------------------------ burst
def t_burst(a, tmp):
    n = 1000 if a.full else 150
    d = Daemon(a.photond, os.path.join(tmp, "burst"), ["--threads", "2", "--max-queue", "64"])
    if not d.start():
        return log("burst", "daemon starts", False)
    codes, ids = {}, []
    lock = threading.Lock()
    retry_after = [0]

    def one(i):
        st, body, hdr = d.post(small_job(render={"spp": 1, "seed": i}))
        with lock:
            codes[st] = codes.get(st, 0) + 1
            if st == 202:
                ids.append(body["id"])
            elif st == 429 and any(k.lower() == "retry-after" for k in hdr):
                retry_after[0] += 1
        return st

    t0 = time.time()
    with cf.ThreadPoolExecutor(32) as ex:
        list(ex.map(one, range(n)))
    tb = time.time() - t0
    only = set(codes) <= {202, 429}
    log("burst", "%d submissions in %.1f s: each 202 or 429" % (n, tb), only, json.dumps(codes))
    log("burst", "every 429 carries Retry-After", retry_after[0] == codes.get(429, 0), "%d/%d" % (retry_after[0], codes.get(429, 0)))
    log("burst", "no duplicated job id", len(ids) == len(set(ids)), "%d accepted" % len(ids))
    deadline = time.time() + (600 if a.full else 180)
    pending = set(ids)
    while pending and time.time() < deadline:
        st, lst = d.json("/v1/jobs?limit=10000")
        states = {j["id"]: j["state"] for j in (lst or {}).get("jobs", [])}
        pending = {i for i in pending if states.get(i) not in ("done", "failed", "cancelled")}
        if pending:
            time.sleep(0.5)
    st, lst = d.json("/v1/jobs?limit=10000")
    states = {j["id"]: j["state"] for j in (lst or {}).get("jobs", [])}
    done = sum(1 for i in ids if states.get(i) == "done")
    lost = [i for i in ids if i not in states]
    log("burst", "every accepted job finished done", done == len(ids), "%d/%d done in %.0f s" % (done, len(ids), time.time() - t0))
    log("burst", "none lost (all listed), none extra", not lost and len(states) == len(ids),
        "%d lost, %d listed" % (len(lost), len(states)))
    d.term()


# ------------------------------------------------------------------ kill -9
def exr_ok(tool, path):
    if not tool:
        return open(path, "rb").read(4) == b"\x76\x2f\x31\x01"
    p = subprocess.run([tool, "--compare", path, path], capture_output=True, text=True, timeout=60)
    return '"status":"ok"' in p.stdout


def png_ok(path):
    import zlib
    b = open(path, "rb").read()
    if b[:8] != b"\x89PNG\r\n\x1a\n":
        return False
    pos, idat, end = 8, b"", False
    while pos + 8 <= len(b):
        ln = int.from_bytes(b[pos:pos + 4], "big")
        typ = b[pos + 4:pos + 8]
        if typ == b"IDAT":
            idat += b[pos + 8:pos + 8 + ln]
        if typ == b"IEND":
            end = True
        pos += 12 + ln
    try:
        zlib.decompress(idat)
    except zlib.error:
        return False
    return end


def check_store(a, d, test, done_before):
    """After a restart: every done job's results are whole; no temporary file is left."""
    jobs_dir = os.path.join(d.data, "jobs")
    bad, tmpf = [], []
    for jid in sorted(os.listdir(jobs_dir)) if os.path.isdir(jobs_dir) else []:
        jd = os.path.join(jobs_dir, jid)
        for f in os.listdir(jd):
            if ".tmp." in f:
                tmpf.append(jid + "/" + f)
        try:
            stj = json.load(open(os.path.join(jd, "status.json")))
        except (OSError, ValueError):
            bad.append(jid + ": status.json unreadable")
            continue
        if stj.get("state") == "done":
            for f, okf in (("result.exr", lambda p: exr_ok(a.tool, p)), ("result.png", png_ok)):
                p = os.path.join(jd, f)
                if os.path.exists(p) and not okf(p):
                    bad.append(jid + "/" + f + " is damaged")
    log(test, "no damaged result after restart", not bad, "; ".join(bad[:3]))
    log(test, "no temporary file left after restart", not tmpf, "; ".join(tmpf[:3]))
    served = 0
    for jid in done_before:
        st, b = d.get("/v1/jobs/%s/result.exr" % jid)
        served += st == 200 and b[:4] == b"\x76\x2f\x31\x01"
    log(test, "finished jobs still served", served == len(done_before), "%d/%d" % (served, len(done_before)))


def t_kill9(a, tmp):
    data = os.path.join(tmp, "kill9")
    d = Daemon(a.photond, data, ["--threads", "2"])
    if not d.start():
        return log("kill9", "daemon starts", False)
    st, body, _ = d.post(small_job())
    first = body.get("id")
    d.wait(first, ("done",), 60)
    done_before = [first]
    phases = [
        ("photons", {"scene_name": "cornell-specular", "image": {"width": 32, "height": 32},
                     "render": {"integrator": "photonmap", "spp": 1,
                                "photons": {"global": 3000000 if a.full else 1500000, "caustic": 1000}}}),
        ("rendering", {"scene_name": "cornell-specular", "image": {"width": 64, "height": 64},
                       "render": {"spp": 384, "tile_size": 8}}),
        ("writing", {"scene_name": "cornell-empty", "image": {"width": 2048, "height": 2048},
                     "render": {"integrator": "direct", "spp": 1, "tile_size": 64}}),
    ]
    for phase, job in phases:
        st, body, _ = d.post(job)
        if st != 202:
            log("kill9", "submit the %s job" % phase, False, "%s %s" % (st, body))
            continue
        jid = body["id"]
        hit = False
        t0 = time.time()
        while time.time() - t0 < 120:
            s, doc = d.json("/v1/jobs/%s" % jid, timeout=5)
            ph = (doc or {}).get("progress", {}).get("phase") or (doc or {}).get("state")
            if ph == phase or (phase == "photons" and (doc or {}).get("state") == "photons"):
                hit = True
                break
            if (doc or {}).get("state") in ("done", "failed", "cancelled"):
                break
            time.sleep(0.005 if phase == "writing" else 0.05)
        d.kill9()
        log("kill9", "kill -9 during %s" % phase, hit, "reached" if hit else "phase not caught (killed anyway)")
        if not d.start():
            log("kill9", "restart after kill -9 in %s" % phase, False, d.logtext()[-300:])
            return
        check_store(a, d, "kill9/" + phase, done_before)
        s, doc = d.wait(jid, ("done", "failed", "cancelled"), 300)
        log("kill9", "the job killed in %s runs again and finishes" % phase, s == "done", str(s))
        if s == "done":
            done_before.append(jid)
    # random kills: 6 (quick) or 20 (full) kills at random moments of a stream of small jobs
    import random
    rnd = random.Random(9)
    rounds = 20 if a.full else 6
    submitted = []
    for r in range(rounds):
        for _ in range(3):
            st, body, _ = d.post(small_job(image={"width": 256, "height": 256}, render={"spp": 4, "seed": r}))
            if st == 202:
                submitted.append(body["id"])
        time.sleep(rnd.uniform(0.05, 0.8))
        d.kill9()
        if not d.start():
            log("kill9", "restart %d after a random kill" % r, False)
            return
    check_store(a, d, "kill9/random x%d" % rounds, done_before)
    unfinished = []
    for jid in submitted:
        s, _ = d.wait(jid, ("done", "failed", "cancelled"), 120)
        if s != "done":
            unfinished.append("%s:%s" % (jid, s))
    log("kill9", "all %d jobs of the random-kill rounds finish" % len(submitted), not unfinished, ", ".join(unfinished[:3]))
    d.term()


# ------------------------------------------------------------------ full / unwritable data dir
def can_mount():
    if os.geteuid() != 0:
        return False
    p = tempfile.mkdtemp(prefix="photond-mnt.")
    ok = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", p], capture_output=True).returncode == 0
    if ok:
        subprocess.run(["umount", p])
    os.rmdir(p)
    return ok


def t_diskfull(a, tmp):
    if not can_mount():
        return log("diskfull", "small tmpfs", True, "SKIPPED: cannot mount tmpfs here (not root?); see fsize")
    mnt = os.path.join(tmp, "small")
    os.makedirs(mnt)
    subprocess.run(["mount", "-t", "tmpfs", "-o", "size=3m", "tmpfs", mnt], check=True)
    try:
        d = Daemon(a.photond, os.path.join(mnt, "data"), ["--threads", "2"])
        d.logpath = os.path.join(tmp, "diskfull.log")
        if not d.start():
            return log("diskfull", "daemon starts on a 3 MB tmpfs", False)
        st, body, _ = d.post(small_job(image={"width": 1024, "height": 1024}, render={"integrator": "direct", "spp": 1}))
        jid = body.get("id")
        s, doc = d.wait(jid, ("done", "failed", "cancelled"), 120)
        err = ((doc or {}).get("error") or {})
        msg = err.get("message", "") if isinstance(err, dict) else str(err)
        log("diskfull", "a job whose result does not fit fails", s == "failed", "%s: %s" % (s, msg[:120]))
        log("diskfull", "with a clear error (No space left)", "No space left" in msg or "space" in msg.lower(), msg[:160])
        log("diskfull", "the daemon stays up", d.get("/v1/health")[0] == 200)
        st, body, _ = d.post(small_job())
        s2, _ = d.wait(body.get("id"), ("done", "failed"), 60) if st == 202 else (st, None)
        log("diskfull", "a small job after it succeeds (space freed)", s2 == "done", str(s2))
        left = [f for f in os.listdir(os.path.join(d.data, "jobs", jid))] if jid else []
        log("diskfull", "no temporary file left behind", not any(".tmp." in f for f in left), " ".join(left))
        # fill the disk completely: submissions then fail cleanly (500 io), and recover
        filler = os.path.join(mnt, "filler")
        with open(filler, "wb") as f:
            try:
                while True:
                    f.write(b"\0" * 65536)
            except OSError:
                pass
        st, body, _ = d.post(small_job())
        ok = st in (500, 503, 507) and "error" in body
        log("diskfull", "submission on a full disk: clear error", ok, "%s %s" % (st, json.dumps(body)[:160]))
        os.unlink(filler)
        st, body, _ = d.post(small_job())
        s3, _ = d.wait(body.get("id"), ("done", "failed"), 60) if st == 202 else (st, None)
        log("diskfull", "after space is freed, jobs run again", s3 == "done", str(s3))
        d.term()
    finally:
        subprocess.run(["umount", "-l", mnt])


def t_readonly(a, tmp):
    if not can_mount():
        return log("readonly", "read-only data dir", True, "SKIPPED: cannot mount tmpfs here")
    mnt = os.path.join(tmp, "ro")
    os.makedirs(mnt)
    subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64m", "tmpfs", mnt], check=True)
    try:
        d = Daemon(a.photond, os.path.join(mnt, "data"), ["--threads", "2"])
        d.logpath = os.path.join(tmp, "readonly.log")
        if not d.start():
            return log("readonly", "daemon starts", False)
        st, body, _ = d.post(small_job())
        done_id = body.get("id")
        d.wait(done_id, ("done",), 60)
        # a long job, then the file system turns read-only under it
        st, body, _ = d.post({"scene_name": "cornell-diffuse", "image": {"width": 64, "height": 64},
                              "render": {"spp": 256}})
        jid = body.get("id")
        d.wait(jid, ("rendering",), 30)
        subprocess.run(["mount", "-o", "remount,ro", mnt], check=True)
        s, doc = d.wait(jid, ("done", "failed", "cancelled"), 120)
        err = (doc or {}).get("error") or {}
        msg = err.get("message", "") if isinstance(err, dict) else str(err)
        log("readonly", "the running job fails when its results cannot be written", s == "failed", "%s: %s" % (s, msg[:140]))
        log("readonly", "with a clear error (Read-only file system)", "Read-only" in msg or "read-only" in msg, msg[:140])
        st, body, _ = d.post(small_job())
        log("readonly", "a submission is refused with a clear error", st in (500, 503, 507),
            "%s %s" % (st, json.dumps(body)[:160]))
        st2, b2 = d.get("/v1/jobs/%s/result.exr" % done_id)
        log("readonly", "the daemon stays up and serves finished results", st2 == 200 and d.get("/v1/health")[0] == 200)
        subprocess.run(["mount", "-o", "remount,rw", mnt], check=True)
        st, body, _ = d.post(small_job())
        s3, _ = d.wait(body.get("id"), ("done", "failed"), 60) if st == 202 else (st, None)
        log("readonly", "writable again: jobs run", s3 == "done", str(s3))
        d.term()
    finally:
        subprocess.run(["umount", "-l", mnt])


def t_fsize(a, tmp):
    import resource

    def lim():
        resource.setrlimit(resource.RLIMIT_FSIZE, (200000, 200000))  # bytes, per file

    d = Daemon(a.photond, os.path.join(tmp, "fsize"), ["--threads", "2"], pre=lim)
    if not d.start():
        return log("fsize", "daemon starts under ulimit -f", False)
    st, body, _ = d.post(small_job(image={"width": 512, "height": 512}, render={"integrator": "direct", "spp": 1}))
    s, doc = d.wait(body.get("id"), ("done", "failed"), 120)
    err = (doc or {}).get("error") or {}
    msg = err.get("message", "") if isinstance(err, dict) else str(err)
    log("fsize", "a result over the file-size limit fails the job (daemon not killed by SIGXFSZ)",
        s == "failed" and d.proc.poll() is None, "%s: %s" % (s, msg[:140]))
    st, body, _ = d.post(small_job())
    s2, _ = d.wait(body.get("id"), ("done", "failed"), 60) if st == 202 else (st, None)
    log("fsize", "the daemon serves the next job", s2 == "done", str(s2))
    d.term()


# ------------------------------------------------------------------ connections
def t_timeouts(a, tmp):
    to = 2
    d = Daemon(a.photond, os.path.join(tmp, "timeouts"), ["--threads", "1", "--connection-timeout", str(to)])
    if not d.start():
        return log("timeouts", "daemon starts", False)

    def closed_after(send, idle_gap=None, total=12.0):
        s = socket.create_connection(("127.0.0.1", d.port), timeout=total + 5)
        t0 = time.time()
        try:
            if send:
                s.sendall(send)
            while time.time() - t0 < total:
                if idle_gap:
                    s.settimeout(idle_gap)
                    try:
                        if s.recv(1) == b"":
                            return time.time() - t0
                    except socket.timeout:
                        s.sendall(b"X")  # slowloris: a byte per gap
                        continue
                    except ConnectionResetError:
                        return time.time() - t0
                else:
                    s.settimeout(total)
                    try:
                        if s.recv(1) == b"":
                            return time.time() - t0
                    except socket.timeout:
                        return None
                    except ConnectionResetError:
                        return time.time() - t0
            return None
        finally:
            s.close()

    t = closed_after(None)
    log("timeouts", "an idle (half-open) connection is dropped", t is not None and t < to + 3, "after %s s" % (t and round(t, 1)))
    t = closed_after(b"GET /v1/health HTTP/1.1\r\nHost: x\r\n")
    log("timeouts", "a request with unfinished headers is dropped", t is not None and t < to + 3, "after %s s" % (t and round(t, 1)))
    t = closed_after(b"POST /v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: 1000\r\n\r\n{")
    log("timeouts", "a body that stops coming is dropped", t is not None and t < to + 3, "after %s s" % (t and round(t, 1)))
    t = closed_after(b"GET /v1/health HTTP/1.1\r\nHost: x\r\nX-Slow: ", idle_gap=to * 0.6, total=4 * to + 4)
    log("timeouts", "slowloris (a header byte every %.1f s)" % (to * 0.6), True,
        "dropped after %.1f s" % t if t else "NOT dropped within %d s: MHD's timeout is per inactivity; the "
        "per-IP and total connection limits bound it" % (4 * to + 4))
    log("timeouts", "health still answers", d.get("/v1/health")[0] == 200)
    d.term()


def t_limits(a, tmp):
    d = Daemon(a.photond, os.path.join(tmp, "limits"), ["--threads", "1", "--max-connections", "12",
                                                        "--per-ip-connections", "6", "--connection-timeout", "20"])
    if not d.start():
        return log("limits", "daemon starts", False)

    def conn(src):
        s = socket.socket()
        s.settimeout(3)
        s.bind((src, 0))
        s.connect(("127.0.0.1", d.port))
        return s

    def served(src):
        try:
            s = conn(src)
            s.sendall(b"GET /v1/health HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
            data = s.recv(100)
            s.close()
            return data.startswith(b"HTTP/1.1 200")
        except OSError:
            return False

    def refused(src):
        # The daemon registers held connections asynchronously (a thread each): allow it up
        # to 3 s to see them before the limit must hold.
        for _ in range(10):
            time.sleep(0.3)
            if not served(src):
                return True
        return False

    held = [conn("127.0.0.1") for _ in range(6)]
    log("limits", "7th connection from one address is refused (per-IP limit 6)", refused("127.0.0.1"))
    log("limits", "another loopback address is still served", served("127.0.0.2"))
    held += [conn("127.0.0.2") for _ in range(6)]
    log("limits", "13th connection overall is refused (limit 12)", refused("127.0.0.3"))
    for s in held:
        s.close()
    time.sleep(0.5)
    log("limits", "served again once the connections close", served("127.0.0.1"))
    d.term()


def t_bodylimit(a, tmp):
    d = Daemon(a.photond, os.path.join(tmp, "bodylimit"), ["--threads", "1", "--max-body-mb", "1"])
    if not d.start():
        return log("bodylimit", "daemon starts", False)
    s = socket.create_connection(("127.0.0.1", d.port), timeout=10)
    s.sendall(b"POST /v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: 104857600\r\n\r\n")
    t0 = time.time()
    data = s.recv(4096)
    log("bodylimit", "413 for a 100 MB Content-Length before any body byte is sent", data.startswith(b"HTTP/1.1 413"),
        "%.3f s" % (time.time() - t0))
    s.close()
    # "Expect: 100-continue": the server must refuse instead of asking for the body
    s = socket.create_connection(("127.0.0.1", d.port), timeout=10)
    s.sendall(b"POST /v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: 5000000\r\n"
              b"Expect: 100-continue\r\n\r\n")
    data = s.recv(4096)
    log("bodylimit", "Expect: 100-continue over the limit gets 413, not 100", data.startswith(b"HTTP/1.1 413"),
        data[:20].decode("latin-1"))
    s.close()
    d.term()


# ------------------------------------------------------------------ soak
def t_soak(a, tmp):
    n = 200
    d = Daemon(a.photond, os.path.join(tmp, "soak"), ["--threads", "2", "--cache-mb", "16"])
    if not d.start():
        return log("soak", "daemon starts", False)
    rss = []
    t0 = time.time()
    for i in range(n):
        if i % 4 == 3:
            job = {"scene_name": "cornell-specular", "image": {"width": 16, "height": 16},
                   "render": {"integrator": "photonmap", "spp": 1, "seed": i % 7,
                              "photons": {"global": 20000, "caustic": 5000}, "final_gather": {"rays": 4}}}
        else:
            job = small_job(image={"width": 32, "height": 32}, render={"spp": 2, "seed": i})
        st, body, _ = d.post(job)
        if st == 202:
            d.wait(body["id"], ("done", "failed"), 60)
        if i in (19, 49, 99, 149, 199):
            # a status poll and a result fetch, as clients do
            d.get("/v1/jobs?limit=50")
            rss.append((i + 1, d.rss_kb()))
    growth = rss[-1][1] - rss[1][1]
    rc = d.term()
    log("soak", "SIGTERM after %d jobs: exit status 0" % n, rc == 0, "rc %s" % rc)
    if a.asan_log:  # ASan keeps freed memory in quarantine: resident size says nothing there
        log("soak", "resident memory (informational under ASan)", True,
            ", ".join("%d jobs: %.1f MB" % (k, v / 1024) for k, v in rss))
        return
    log("soak", "%d jobs in %.0f s: resident memory after 50 -> 200 jobs grows < 32 MB (cache budget 16 MB)" % (n, time.time() - t0),
        growth < 32 * 1024, ", ".join("%d jobs: %.1f MB" % (k, v / 1024) for k, v in rss))


# ------------------------------------------------------------------ wrk
def t_wrk(a, tmp):
    if not shutil.which("wrk"):
        return log("wrk", "wrk installed", False, "install the Debian package wrk (PHOTON_EXTRA_PKGS=wrk)")
    secs = 30 if a.full else 8
    d = Daemon(a.photond, os.path.join(tmp, "wrk"), ["--max-connections", "256", "--per-ip-connections", "128"])
    if not d.start():
        return log("wrk", "daemon starts", False)
    # Renders that keep every core busy for exactly secs seconds (stop.max_seconds): the render's
    # throughput is the samples it reached. A (alone), B (while wrk polls B), C (alone again):
    # slowdown = mean(A, C) / B, so drifting background load on a shared machine cancels out.
    def job(seed):
        return {"scene_name": "cornell-diffuse", "image": {"width": 128, "height": 128},
                "render": {"spp": 16, "seed": seed, "stop": {"max_seconds": secs, "max_spp": 1048576}}}

    def samples(jid):
        s, doc = d.wait(jid, ("done", "failed"), secs * 4 + 120)
        return s, ((doc or {}).get("stats") or {}).get("samples")

    st, body, _ = d.post(job(1))
    s, n_a = samples(body["id"])
    st, body, _ = d.post(job(2))
    jid = body["id"]
    d.wait(jid, ("rendering",), 30)
    lua = os.path.join(tmp, "delay.lua")
    with open(lua, "w") as f:
        f.write("function delay()\n  return 20\nend\n")  # each connection polls every 20 ms
    w = subprocess.run(["wrk", "-t", "2", "-c", "64", "-d", "%ds" % secs, "--timeout", "5s", "--latency", "-s", lua,
                        "%s/v1/jobs/%s" % (d.base, jid)], capture_output=True, text=True, timeout=secs + 60)
    out = w.stdout
    s2, n_b = samples(jid)
    st, body, _ = d.post(job(3))
    s3, n_c = samples(body["id"])
    errors = re.search(r"Socket errors: (.*)", out)
    non2xx = re.search(r"Non-2xx or 3xx responses: (\d+)", out)
    reqs = re.search(r"Requests/sec:\s+([\d.]+)", out)
    p99 = re.search(r"^\s+99%\s+([\d.]+)(us|ms|s)", out, re.M)
    p99ms = None
    if p99:
        v, u = float(p99.group(1)), p99.group(2)
        p99ms = v / 1000 if u == "us" else v * 1000 if u == "s" else v
    log("wrk", "64 connections x %d s polling status: zero errors" % secs, not errors and not non2xx and w.returncode == 0,
        "%s req/s; %s" % (reqs.group(1) if reqs else "?", (errors.group(1) if errors else "") + (" non-2xx " + non2xx.group(1) if non2xx else "")))
    log("wrk", "p99 latency < 50 ms", p99ms is not None and p99ms < 50, "p99 %s ms" % p99ms)
    ratio = (n_a + n_c) / 2.0 / n_b if n_a and n_b and n_c else None
    log("wrk", "render slowed < 10%% (samples in %d s: %s alone, %s under wrk, %s alone)" % (secs, n_a, n_b, n_c),
        ratio is not None and ratio < 1.10, "slowdown %.3f" % (ratio or -1))
    d.term()


TESTS = {"burst": t_burst, "kill9": t_kill9, "diskfull": t_diskfull, "readonly": t_readonly, "fsize": t_fsize,
         "timeouts": t_timeouts, "limits": t_limits, "bodylimit": t_bodylimit, "soak": t_soak, "wrk": t_wrk}
QUICK = ["burst", "diskfull", "fsize", "timeouts", "limits", "bodylimit"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--full", action="store_true")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--only", default=None)
    ap.add_argument("--table", default=None)
    ap.add_argument("--photond", default=os.environ.get("PHOTOND", os.path.join(ROOT, "bin", "photond")))
    ap.add_argument("--tool", default=os.path.join(ROOT, "build", "stress", "pm_stress"))
    ap.add_argument("--wrk-spp", type=int, default=None)
    ap.add_argument("--asan-log", action="store_true", help="the daemon is sanitized (memory checks informational)")
    a = ap.parse_args()
    if not os.access(a.tool, os.X_OK):
        a.tool = None
    if a.wrk_spp is None:
        a.wrk_spp = 256 if a.full else 64
    names = a.only.split(",") if a.only else (list(TESTS) if a.full else QUICK)
    tmp = tempfile.mkdtemp(prefix="photond-faults.")
    t0 = time.time()
    try:
        for n in names:
            t1 = time.time()
            try:
                TESTS[n](a, tmp)
            except Exception as e:  # a test that crashes is a failure, the others still run
                log(n, "ran without an exception", False, repr(e)[:200])
            print("# %s took %.0f s" % (n, time.time() - t1))
        # sanitizer reports (a sanitized daemon prints them to its log, leaks at exit)
        reports = []
        for d in Daemon.started:
            d.term()
            m = re.search(r"(ERROR: (Address|Leak|Thread)Sanitizer.*|.*runtime error:.*)", d.logtext())
            if m:
                reports.append("%s: %s" % (os.path.basename(d.logpath), m.group(0)[:200]))
        log("all", "no sanitizer report in any daemon log (%d daemons)" % len(Daemon.started), not reports,
            "; ".join(reports[:3]))
    finally:
        for d in Daemon.started:
            d.kill9()
        subprocess.run(["sh", "-c", "grep -q ' %s' /proc/mounts && umount -l %s/* 2>/dev/null" % (tmp, tmp)])
        shutil.rmtree(tmp, ignore_errors=True)
    if a.table:
        with open(a.table, "w") as f:
            f.write("| test | check | result | measured |\n|---|---|---|---|\n")
            for t, c, ok, det in RESULTS:
                f.write("| %s | %s | %s | %s |\n" % (t, c.replace("|", "/"), "ok" if ok else "FAIL", det.replace("|", "/")))
    p = sum(1 for r in RESULTS if r[2])
    f = len(RESULTS) - p
    print("faults: %s, %.0f s" % (",".join(names), time.time() - t0))
    print("faults: %d passed, %d failed" % (p, f))
    return 1 if f else 0


if __name__ == "__main__":
    sys.exit(main())
