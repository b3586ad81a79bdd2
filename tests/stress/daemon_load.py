#!/usr/bin/env python3
"""daemon_load.py — the daemon's locks and its long life under load (issue 15, items 6 and 7).

latency: one large render (2048x2048 by default) while 64 pollers (GET /v1/jobs/ID every 0.25 s)
  and 8 preview clients (GET /v1/jobs/ID/preview.png every 1 s, in a child process) hit the
  daemon. Checks: no error (every answer 200), the pollers' p99 latency < 50 ms, and the render
  slowed by < 5%. The render's speed is stats.times.render_s of a fixed-work job (fixed spp),
  alone (A, C, D) and under the clients (B, B2), interleaved: slowdown = mean(B, B2) /
  mean(A, C, D), so drifting background load on a shared machine mostly cancels out. Preview
  latencies are reported too.
soak: N tiny jobs (8x8, direct, 1 spp) through a daemon with --keep-jobs K, a few submitters at a
  time. Resident memory (/proc/PID/status VmRSS) is sampled every N/10 jobs; after warm-up (the
  first N/10 jobs) it must stay flat (growth < 8 MB); the job directories on disk never exceed
  K + the jobs in flight; lookups of a kept id and of a removed id (404) keep the same latency
  (median of 100 at the end < 2x the median after warm-up + 2 ms); every removed job is 404 and
  its directory gone.
exercise: every shared path at once for a few seconds, no timing check (test-tsan runs it
  against the ThreadSanitizer build).
retention: deterministic policy checks: --keep-jobs 2 keeps the two newest finished jobs (the
  others answer 404 and lose their directory); a result being fetched slowly is not removed
  until its response is done; --keep-days removes jobs by age.

Usage: daemon_load.py [--photond BIN] [--only latency,soak,retention] [--jobs N] [--size PX]
Prints one line per check and "daemon_load: N passed, M failed" last; exit status 1 on any failure.
"""
import argparse
import http.client
import os
import shutil
import socket
import statistics
import sys
import tempfile
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from faults import Daemon, RESULTS, log, ROOT  # noqa: E402


SANITIZED = bool(os.environ.get("PHOTON_SANITIZED"))


def pct(xs, p):
    if not xs:
        return float("nan")
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(round(p / 100.0 * (len(xs) - 1))))]


def conn(d, timeout=30):
    return http.client.HTTPConnection("127.0.0.1", d.port, timeout=timeout)


def timed_get(c, path):
    t0 = time.perf_counter()
    c.request("GET", path)
    r = c.getresponse()
    body = r.read()
    return r.status, body, time.perf_counter() - t0


# ------------------------------------------------------------------ latency
def clients(port, path, n, think, stop, out, png):
    """In a child process (its own interpreter lock: 64 threads in one Python process would
    measure mostly the wait for that lock): n threads GETting path until stop is set; sends
    the latencies and errors back through out."""
    lat, errors, lock = [], [], threading.Lock()

    def one():
        c = http.client.HTTPConnection("127.0.0.1", port, timeout=120)
        while not stop.is_set():
            try:
                s, b, dt = timed_get(c, path)
            except (OSError, http.client.HTTPException) as e:
                with lock:
                    errors.append("%s: %r" % (path, e))
                c = http.client.HTTPConnection("127.0.0.1", port, timeout=120)
                continue
            with lock:
                lat.append(dt)
                if s != 200 or (png and b[:4] != b"\x89PNG"):
                    errors.append("%s: HTTP %d" % (path, s))
            time.sleep(think)

    ts = [threading.Thread(target=one, daemon=True) for _ in range(n)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    out.send((lat, errors))


def t_latency(a, tmp):
    import multiprocessing as mp
    d = Daemon(a.photond, os.path.join(tmp, "lat"), ["--threads", "2", "--max-connections", "256",
                                                      "--per-ip-connections", "128"])
    if not d.start():
        return log("latency", "daemon starts", False)

    def job(seed):
        return {"scene_name": "cornell-diffuse", "image": {"width": a.size, "height": a.size},
                "outputs": ["exr", "png"],
                "render": {"integrator": "direct", "spp": a.spp, "seed": seed, "tile_size": 32}}

    def render_s(jid, secs=1800):
        # waits through the job list, not by long-polling the job: the daemon's log times of
        # GET /v1/jobs/ID are then the pollers' alone
        t0 = time.time()
        while time.time() - t0 < secs:
            _, lst = d.json("/v1/jobs?limit=10")
            mine = [j for j in (lst or {}).get("jobs", []) if j.get("id") == jid]
            if mine and mine[0].get("state") in ("done", "failed", "cancelled"):
                break
            time.sleep(0.5)
        st, doc = d.json("/v1/jobs/%s" % jid)
        return (doc or {}).get("state"), (((doc or {}).get("stats") or {}).get("times") or {}).get("render_s")

    def alone(seed):
        st, body, _ = d.post(job(seed))
        return render_s(body["id"]) if st == 202 else (None, None)

    poll_lat, prev_lat, errors = [], [], []

    def loaded(seed):
        st, body, _ = d.post(job(seed))
        if st != 202:
            return None, None
        jid = body["id"]
        t0 = time.time()
        while (d.json("/v1/jobs/%s" % jid)[1] or {}).get("state") != "rendering" and time.time() - t0 < 300:
            time.sleep(0.2)
        stop = mp.Event()
        kids = []  # (process, pipe, latencies)
        per = 16   # pollers per process
        groups = [("/v1/jobs/%s" % jid, min(per, a.pollers - i), a.think, False, poll_lat)
                  for i in range(0, a.pollers, per)]
        groups.append(("/v1/jobs/%s/preview.png" % jid, a.previews, a.preview_think, True, prev_lat))
        for path, n, think, png, sink in groups:
            rx, tx = mp.Pipe(duplex=False)
            p = mp.Process(target=clients, args=(d.port, path, n, think, stop, tx, png))
            p.start()
            kids.append((p, rx, sink))
        r = render_s(jid)
        stop.set()
        for p, rx, sink in kids:
            if rx.poll(150):
                lat, errs = rx.recv()
                sink.extend(lat)
                errors.extend(errs)
            else:
                errors.append("a client process did not report")
            p.join(10)
        return r

    # A alone, B loaded, C alone, B2 loaded, D alone: slowdown = mean(B, B2) / mean(A, C, D), so
    # drifting background load on a shared machine mostly cancels out
    runs = [alone(1), loaded(2), alone(3), loaded(4), alone(5)]
    d.term()
    ok_runs = all(st == "done" and r for st, r in runs)
    log("latency", "renders A, B (loaded), C, B2 (loaded), D done", bool(ok_runs), " ".join(str(st) for st, _ in runs))
    if not ok_runs:
        return
    # the daemon's own view: its log line per request ("http GET PATH 200 0.3ms") measures from
    # the request's arrival to the end of the response, without the clients' scheduling
    srv = []
    try:
        for line in open(d.logpath):
            parts = line.split()
            if len(parts) >= 5 and parts[1] == "http" and parts[2] == "GET" and parts[3].count("/") == 3 \
                    and "?" not in parts[3] and parts[5].endswith("ms"):
                srv.append(float(parts[5][:-2]))
    except (OSError, ValueError, IndexError):
        pass
    t = [r for _, r in runs]
    base = (t[0] + t[2] + t[4]) / 3
    slow = (t[1] + t[3]) / 2 / base - 1
    log("latency", "%d pollers + %d preview clients: no error" % (a.pollers, a.previews), not errors,
        "%d polls, %d previews%s" % (len(poll_lat), len(prev_lat), (", first: " + errors[0]) if errors else ""))
    p50, p99, mx = pct(poll_lat, 50) * 1e3, pct(poll_lat, 99) * 1e3, max(poll_lat) * 1e3
    log("latency", "poll p99 < 50 ms", p99 < 50, "p50 %.1f ms, p99 %.1f ms, max %.1f ms over %d polls"
        % (p50, p99, mx, len(poll_lat)))
    log("latency", "server side: status answers (daemon log, all GET /v1/jobs/ID)", len(srv) > 0,
        "p50 %.2f ms, p99 %.2f ms, max %.1f ms over %d" % (pct(srv, 50), pct(srv, 99), max(srv or [0]), len(srv)))
    log("latency", "previews answered", len(prev_lat) > 0, "p50 %.1f ms, p99 %.1f ms, max %.1f ms over %d previews"
        % (pct(prev_lat, 50) * 1e3, pct(prev_lat, 99) * 1e3, max(prev_lat or [0]) * 1e3, len(prev_lat)))
    log("latency", "render slowed < 5%% (%dx%d, %d spp)" % (a.size, a.size, a.spp), slow < 0.05,
        "render_s A %.2f, B %.2f, C %.2f, B2 %.2f, D %.2f: %+.1f%%; load average %.1f"
        % (t[0], t[1], t[2], t[3], t[4], slow * 100, os.getloadavg()[0]))


# ------------------------------------------------------------------ exercise
def t_exercise(a, tmp):
    """Every shared path at once, briefly, with no timing check (for the ThreadSanitizer build,
    `make test-tsan`): a multi-pass render (curve published after each pass) polled, long-polled
    and previewed by concurrent clients, then a second one cancelled while clients read it."""
    import multiprocessing as mp
    d = Daemon(a.photond, os.path.join(tmp, "ex"), ["--threads", "2", "--keep-jobs", "3"])
    if not d.start():
        return log("exercise", "daemon starts", False)

    def job(seed, cap):
        return {"scene_name": "cornell-diffuse", "image": {"width": 96, "height": 96},
                "render": {"integrator": "direct", "seed": seed, "tile_size": 16,
                           "stop": {"target_error": 1e-9, "pass_spp": 1, "max_spp": cap}}}

    errors, n = [], 0
    for seed, cancel in ((1, False), (2, True)):
        st, body, _ = d.post(job(seed, 100000 if cancel else 6))
        if st != 202:
            errors.append("POST %s" % st)
            continue
        jid = body["id"]
        stop = mp.Event()
        kids = []
        for path, k, think, png in (("/v1/jobs/%s" % jid, 6, 0.02, False),
                                    ("/v1/jobs/%s?wait=1" % jid, 4, 0.0, False),
                                    ("/v1/jobs", 2, 0.05, False),
                                    ("/v1/jobs/%s/preview.png" % jid, 3, 0.05, False)):
            rx, tx = mp.Pipe(duplex=False)
            p = mp.Process(target=clients, args=(d.port, path, k, think, stop, tx, png))
            p.start()
            kids.append((p, rx, path))
        if cancel:
            t0 = time.time()
            while (d.json("/v1/jobs/%s" % jid)[1] or {}).get("state") != "rendering" and time.time() - t0 < 300:
                time.sleep(0.1)
            time.sleep(1)
            c = conn(d)
            c.request("DELETE", "/v1/jobs/%s" % jid)
            r = c.getresponse()
            r.read()
            if r.status != 202:
                errors.append("DELETE %d" % r.status)
        s_, doc = d.wait(jid, ("done", "failed", "cancelled"), 600)
        if s_ != ("cancelled" if cancel else "done"):
            errors.append("job %s ended %s" % (jid, s_))
        time.sleep(0.5)  # the clients also read the finished job
        stop.set()
        for p, rx, path in kids:
            if rx.poll(120):
                lat, errs = rx.recv()
                n += len(lat)
                # previews: 200 while rendering, 409 before and after (no PNG output)
                errors.extend(e for e in errs if not (path.endswith("preview.png") and e.endswith("HTTP 409")))
            else:
                errors.append("a client process did not report")
            p.join(10)
    for i in range(4):  # a few more finish: retention removes jobs while the list is read
        st, body, _ = d.post({"scene_name": "cornell-empty", "image": {"width": 8, "height": 8},
                              "render": {"spp": 1}})
        if st == 202:
            d.wait(body["id"], ("done",), 120)
    rc = d.term()
    log("exercise", "multi-pass render and a cancel, concurrent clients (%d requests): no error" % n, not errors,
        "first: %s" % errors[:3] if errors else "")
    log("exercise", "SIGTERM: exit status 0", rc == 0, "rc %s" % rc)


# ------------------------------------------------------------------ soak
def dir_jobs(data):
    p = os.path.join(data, "jobs")
    return [n for n in os.listdir(p) if not n.startswith(".")]


def t_soak(a, tmp):
    n, keep, inflight = a.jobs, a.keep, 8
    data = os.path.join(tmp, "soak")
    d = Daemon(a.photond, data, ["--threads", "2", "--cache-mb", "16", "--keep-jobs", str(keep),
                                 "--max-queue", "64"])
    if not d.start():
        return log("soak", "daemon starts", False)
    tiny = {"scene_name": "cornell-empty", "image": {"width": 8, "height": 8},
            "render": {"integrator": "direct", "spp": 1, "threads": 1}}
    lock = threading.Lock()
    state = {"next": 0, "ids": [], "errors": [], "max_dirs": 0}

    def submitter():
        c = conn(d)
        while True:
            with lock:
                if state["next"] >= n:
                    return
                state["next"] += 1
            try:
                import json
                c.request("POST", "/v1/jobs", body=json.dumps(tiny), headers={"Content-Type": "application/json"})
                r = c.getresponse()
                doc = json.loads(r.read())
                if r.status != 202:
                    with lock:
                        state["errors"].append("POST %d" % r.status)
                    continue
                jid = doc["id"]
                while True:  # long-poll until finished
                    c.request("GET", "/v1/jobs/%s?wait=10" % jid)
                    r = c.getresponse()
                    doc = json.loads(r.read())
                    if doc.get("state") in ("done", "failed", "cancelled"):
                        break
                with lock:
                    state["ids"].append(jid)
                    if doc.get("state") != "done":
                        state["errors"].append("%s %s" % (jid, doc.get("state")))
            except (OSError, http.client.HTTPException, ValueError) as e:
                with lock:
                    state["errors"].append(repr(e))
                c = conn(d)

    def lookups(ids, k=100):
        c = conn(d)
        lat = []
        for i in range(k):
            s, _, dt = timed_get(c, "/v1/jobs/%s" % ids[i % len(ids)])
            lat.append(dt)
        return statistics.median(lat) * 1e3

    rss, look, disk = [], [], []
    t0 = time.time()
    workers = [threading.Thread(target=submitter, daemon=True) for _ in range(inflight)]
    for w in workers:
        w.start()
    step = max(1, n // 10)
    mark = step
    while any(w.is_alive() for w in workers):
        time.sleep(0.2)
        nd = len(dir_jobs(data))
        with lock:
            done = len(state["ids"])
            state["max_dirs"] = max(state["max_dirs"], nd)
            recent = state["ids"][-min(keep, 20):]
            early = state["ids"][:20]
        if done >= mark:
            mark += step
            rss.append((done, d.rss_kb()))
            disk.append((done, nd))
            if recent and done > keep + 40:
                look.append((done, lookups(recent), lookups(early)))
    elapsed = time.time() - t0
    rss.append((len(state["ids"]), d.rss_kb()))
    ids = state["ids"]
    log("soak", "%d jobs done in %.0f s (%.0f jobs/s), no error" % (len(ids), elapsed, len(ids) / elapsed),
        len(ids) == n and not state["errors"], (state["errors"][:3] and "first: %s" % state["errors"][:3]) or "")
    warm = [v for k, v in rss if k >= step]
    growth = (max(warm) - warm[0]) / 1024 if warm else 1e9
    rss_txt = "; ".join("%d: %.1f MB" % (k, v / 1024) for k, v in rss)
    if SANITIZED:  # ASan keeps freed memory in quarantine: resident size says nothing there
        log("soak", "resident memory (informational in a sanitized build)", True, rss_txt)
    else:
        log("soak", "resident memory flat after %d jobs (growth < 8 MB)" % step, growth < 8, rss_txt)
    bound = keep + inflight + 1
    log("soak", "job directories on disk <= keep-jobs %d + %d in flight" % (keep, inflight + 1),
        state["max_dirs"] <= bound, "max %d; at the end %d" % (state["max_dirs"], len(dir_jobs(data))))
    if len(look) >= 2:
        (k0, kept0, gone0), (k1, kept1, gone1) = look[0], look[-1]
        flat = kept1 < 2 * kept0 + 2 and gone1 < 2 * gone0 + 2
        log("soak", "lookups constant time (kept and removed ids)%s" % (" (informational with --ci)" if a.ci else ""),
            flat or a.ci,
            "after %d jobs: %.2f / %.2f ms, after %d: %.2f / %.2f ms (median of 100)" % (k0, kept0, gone0, k1, kept1, gone1))
    st, _ = d.json("/v1/jobs/%s" % ids[0])
    gone = not os.path.exists(os.path.join(data, "jobs", ids[0]))
    log("soak", "the first job was removed (404, no directory)", st == 404 and gone, "HTTP %s" % st)
    st, _ = d.json("/v1/jobs/%s" % ids[-1])
    log("soak", "the last job is kept", st == 200, "HTTP %s" % st)
    rc = d.term()
    log("soak", "SIGTERM: exit status 0", rc == 0, "rc %s" % rc)


# ------------------------------------------------------------------ retention
def t_retention(a, tmp):
    data = os.path.join(tmp, "ret")
    d = Daemon(a.photond, data, ["--threads", "2", "--keep-jobs", "2"])
    if not d.start():
        return log("retention", "daemon starts", False)

    def run(job):
        st, body, _ = d.post(job)
        if st != 202:
            return None
        s, _ = d.wait(body["id"], ("done", "failed", "cancelled"), 120)
        return body["id"] if s == "done" else None

    def gone(jid, secs=20):
        # the sweep runs on the scheduler right after a job's "done" is visible: wait for it
        t0 = time.time()
        while time.time() - t0 < secs:
            if d.json("/v1/jobs/%s" % jid)[0] == 404:
                return True
            time.sleep(0.05)
        return False

    tiny = {"scene_name": "cornell-empty", "image": {"width": 8, "height": 8}, "render": {"spp": 1}}
    ids = [run(tiny) for _ in range(4)]
    gone(ids[1])
    codes = [d.json("/v1/jobs/%s" % j)[0] for j in ids]
    t0 = time.time()  # a job still referenced by a finishing poll loses its files a moment later
    while True:
        dirs = [os.path.isdir(os.path.join(data, "jobs", j)) for j in ids if j]
        if dirs == [False, False, True, True] or time.time() - t0 > 10:
            break
        time.sleep(0.05)
    log("retention", "--keep-jobs 2: the two oldest of 4 are gone (404, no directory)",
        None not in ids and codes == [404, 404, 200, 200] and dirs == [False, False, True, True],
        "codes %s, dirs %s" % (codes, dirs))

    # a slow fetch keeps its job: a big result.exr read through a 4 KB receive window
    big = {"scene_name": "cornell-diffuse", "image": {"width": 1024, "height": 1024},
           "render": {"integrator": "direct", "spp": 1}}
    bid = run(big)
    size = os.path.getsize(os.path.join(data, "jobs", bid, "result.exr")) if bid else 0
    s = socket.socket()
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    s.connect(("127.0.0.1", d.port))
    s.sendall(("GET /v1/jobs/%s/result.exr HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n" % bid).encode())
    s.recv(1024)  # the response has started
    later = [run(tiny) for _ in range(3)]  # each finish sweeps: bid is past --keep-jobs 2
    # bid is retired at once (new lookups miss it) but its files stay while the fetch runs
    retired = None not in later and gone(bid) and gone(later[0])
    kept = [d.json("/v1/jobs/%s" % j)[0] for j in later[1:]] if None not in later else []
    dir_during = bid is not None and os.path.isdir(os.path.join(data, "jobs", bid))
    got = 1024
    s.settimeout(60)
    while True:
        b = s.recv(1 << 16)
        if not b:
            break
        got += len(b)
    s.close()
    log("retention", "a job whose result is being fetched keeps its files until the fetch ends (%d KB EXR)"
        % (size // 1024), bid is not None and retired and kept == [200, 200] and dir_during and got > size,
        "retired (404): %s; the two newest: %s; directory during the fetch: %s; received %d of %d bytes"
        % (retired, kept, dir_during, got, size))
    t0 = time.time()
    while bid and os.path.exists(os.path.join(data, "jobs", bid)) and time.time() - t0 < 20:
        time.sleep(0.05)
    log("retention", "... and removed once the fetch is done", bid is not None and
        not os.path.exists(os.path.join(data, "jobs", bid)), "directory: %s" %
        (bid and os.path.exists(os.path.join(data, "jobs", bid))))
    d.term()

    # --keep-days by age: 0.00005 days = 4.3 s
    data2 = os.path.join(tmp, "ret2")
    d = Daemon(a.photond, data2, ["--threads", "2", "--keep-days", "0.00005"])
    if not d.start():
        return log("retention", "daemon starts (keep-days)", False)
    old = run(tiny)
    time.sleep(5)
    new = run(tiny)  # its finish sweeps
    c_old = 404 if gone(old) else 200
    c_new = d.json("/v1/jobs/%s" % new)[0]
    log("retention", "--keep-days: a job finished 5 s ago is removed, a new one kept (4.3 s policy)",
        c_old == 404 and c_new == 200 and not os.path.exists(os.path.join(data2, "jobs", old)),
        "old %s, new %s" % (c_old, c_new))
    d.term()
    # a restart applies the policy to recovered jobs
    time.sleep(4.5)
    d = Daemon(a.photond, data2, ["--threads", "2", "--keep-days", "0.00005"])
    d.start()
    log("retention", "after a restart recovered jobs past the policy are removed",
        d.json("/v1/jobs/%s" % new)[0] == 404 and dir_jobs(data2) == [], "dirs %s" % dir_jobs(data2))
    d.term()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--photond", default=os.path.join(ROOT, "bin", "photond"))
    ap.add_argument("--only", default="retention,latency,soak")
    ap.add_argument("--size", type=int, default=2048)
    ap.add_argument("--spp", type=int, default=4)
    ap.add_argument("--pollers", type=int, default=64)
    ap.add_argument("--previews", type=int, default=8)
    ap.add_argument("--think", type=float, default=0.25, help="seconds between a poller's requests")
    ap.add_argument("--preview-think", type=float, default=1.0, help="seconds between a preview client's requests")
    ap.add_argument("--jobs", type=int, default=10000)
    ap.add_argument("--keep", type=int, default=100)
    ap.add_argument("--ci", action="store_true",
                    help="make test: lookup latency reported, not checked (a shared machine's load moves it)")
    a = ap.parse_args()
    if SANITIZED:
        a.jobs = min(a.jobs, 300)
    tmp = tempfile.mkdtemp(prefix="photond-load.")
    try:
        for name in a.only.split(","):
            {"latency": t_latency, "soak": t_soak, "retention": t_retention, "exercise": t_exercise}[name](a, tmp)
    finally:
        for dm in Daemon.started:
            dm.kill9()
        shutil.rmtree(tmp, ignore_errors=True)
    npass = sum(1 for r in RESULTS if r[2])
    nfail = len(RESULTS) - npass
    print("daemon_load: %d passed, %d failed" % (npass, nfail))
    sys.exit(1 if nfail else 0)


if __name__ == "__main__":
    main()
