#!/usr/bin/env python3
"""lying_peer.py — a farm "peer" that lies (tests/farm/test_maps_farm.sh): answers every
GET /v1/maps/KEY with the next file of a list, in order (then 404), and appends the request's
path and Authorization header to LOG, one line each, so the test can check the daemon sent its
bearer token. Each file lies in one way (another key's valid maps, a flipped byte, lying counts
with correct checksums, too large...); the daemon asking must reject every one and trace.

  lying_peer.py PORT LOG FILE...
"""
import http.server
import sys

port, log, files = int(sys.argv[1]), sys.argv[2], sys.argv[3:]
served = [0]


class H(http.server.BaseHTTPRequestHandler):
    def do_GET(self):
        with open(log, "a") as f:
            f.write("%s\t%s\n" % (self.path, self.headers.get("Authorization", "")))
        if self.path == "/v1/health":
            body, code = b'{"status":"ok"}', 200
        elif not self.path.startswith("/v1/maps/") or served[0] >= len(files):
            body, code = b'{"error":{"code":"not_found","message":"no maps","field":null}}', 404
        else:
            body, code = open(files[served[0]], "rb").read(), 200
            served[0] += 1
        self.send_response(code)
        self.send_header("Content-Type", "application/octet-stream")
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        try:
            self.wfile.write(body)
        except (BrokenPipeError, ConnectionResetError):
            pass  # the daemon hung up on a file over its size limit: as it should

    def log_message(self, *a):
        pass


http.server.HTTPServer(("127.0.0.1", port), H).serve_forever()
