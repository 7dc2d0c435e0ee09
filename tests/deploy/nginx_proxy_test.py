#!/usr/bin/env python3
"""deploy/nginx/stsculpt.conf for real: nginx (as the test's own user, in a temporary prefix, with a
self-signed certificate made here by openssl) in front of two stsculpt-server replicas that share a
throwaway PostgreSQL library and one state dir, as deploy/scale-out.md describes. Checks that

  (a) requests pass through TLS (certificate verified against the one made here) and plain HTTP is
      redirected to HTTPS; the body limit is the server's;
  (b) an animation's event stream delivers a revision event through the proxy while the stream is
      still open (unbuffered), with the token in ?token= as a browser's EventSource sends it;
  (c) routing: each user's requests (header or ?token=) land on one replica, the one holding the
      user's animation and jobs; users spread over both replicas.

The shipped configuration is used as it is except for the lines that name ports, replicas and
certificate paths. Needs: STSCULPT_BIN_DIR (build/bin); nginx, openssl, PostgreSQL 15 server
binaries (deploy/install-deps.sh)."""
import http.client
import json
import os
import pwd
import re
import shutil
import signal
import socket
import ssl
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BIN = os.environ["STSCULPT_BIN_DIR"]
PG_BIN = "/usr/lib/postgresql/15/bin/"
ADMIN = "admin-token-for-the-proxy-test"
TIMEOUT = 60  # seconds for anything to happen; the machine may be loaded


def fail(message):
    print("FAIL: " + message, file=sys.stderr)
    sys.exit(1)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def run(command, **kw):
    r = subprocess.run(command, capture_output=True, text=True, **kw)
    if r.returncode != 0:
        fail(f"{' '.join(command)} exited {r.returncode}: {r.stdout}{r.stderr}")
    return r.stdout


def wait_for(what, predicate):
    deadline = time.monotonic() + TIMEOUT
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    fail(f"timed out waiting for {what}")


class Cluster:
    """PostgreSQL on a unix socket in `folder`, run as `postgres` when the test runs as root."""

    def __init__(self, folder):
        self.dir, self.port = folder, free_port()
        self.as_owner = ["runuser", "-u", "postgres", "--"] if os.geteuid() == 0 else []
        if os.geteuid() == 0:
            pw = pwd.getpwnam("postgres")
            os.chown(folder, pw.pw_uid, pw.pw_gid)
        run(self.as_owner + [PG_BIN + "initdb", "-N", "-D", folder + "/data", "--auth=trust", "-U", "postgres"])
        run(self.as_owner + [PG_BIN + "pg_ctl", "-D", folder + "/data", "-l", folder + "/data/server.log", "-o",
                             f"-p {self.port} -k {folder} -c listen_addresses='' -c fsync=off", "-w", "start"])
        self.uri = f"postgresql:///postgres?host={folder}&port={self.port}&user=postgres"

    def stop(self):
        subprocess.run(self.as_owner + [PG_BIN + "pg_ctl", "-D", self.dir + "/data", "-m", "immediate", "-w", "stop"],
                       capture_output=True)


class Replica:
    def __init__(self, name, work, library, state_dir):
        self.name, self.log_path = name, os.path.join(work, name + ".log")
        self.log = open(self.log_path, "w")
        self.process = subprocess.Popen(
            [BIN + "/stsculpt-server", "--host", "127.0.0.1", "--port", "0", "--data-root", ROOT + "/deploy/demo",
             "--state-dir", state_dir, "--library", library, "--admin-token", ADMIN, "--threads", "16", "--jobs", "1"],
            stdout=self.log, stderr=subprocess.STDOUT)
        found = wait_for(name + " to listen", lambda: re.search(r"listening on http://127\.0\.0\.1:(\d+)/", self.text())
                         or (self.process.poll() is not None and fail(f"{name} exited: {self.text()}")))
        self.port = int(found.group(1))

    def text(self):
        with open(self.log_path) as f:
            return f.read()

    def stop(self):
        self.process.send_signal(signal.SIGTERM)
        code = self.process.wait(timeout=TIMEOUT)
        self.log.close()
        return code


def nginx_config(work, https_port, http_port, replicas):
    """The shipped file with its ports, replicas and certificate paths replaced (each replacement
    must apply), inside a minimal nginx.conf for a temporary prefix."""
    with open(ROOT + "/deploy/nginx/stsculpt.conf") as f:
        conf = f.read()
    upstreams = "".join(f"    server 127.0.0.1:{r.port} max_fails=3 fail_timeout=10s;\n" for r in replicas)
    replacements = [
        (r"(    server 127\.0\.0\.1:808\d max_fails=3 fail_timeout=10s;\n)+", upstreams),
        (r"listen 443 ssl http2;", f"listen 127.0.0.1:{https_port} ssl http2;"),
        (r"listen 80;", f"listen 127.0.0.1:{http_port};"),
        (r"    listen \[::\]:(80|443)[^;]*;\n", ""),
        (r"/etc/ssl/stsculpt/fullchain\.pem", work + "/cert.pem"),
        (r"/etc/ssl/stsculpt/privkey\.pem", work + "/key.pem"),
        (r"/var/log/nginx/stsculpt\.access\.log", work + "/access.log"),
        (r"return 301 https://\$host\$request_uri;", f"return 301 https://$host:{https_port}$request_uri;"),
    ]
    for pattern, replacement in replacements:
        conf, n = re.subn(pattern, replacement.replace("\\", "\\\\"), conf)
        if n == 0:
            fail(f"deploy/nginx/stsculpt.conf has no line matching {pattern!r}: the test no longer matches it")
    with open(work + "/stsculpt.conf", "w") as f:
        f.write(conf)
    temp = "".join(f"    {kind}_temp_path {work}/{kind}_temp;\n" for kind in ("client_body", "proxy", "fastcgi", "uwsgi", "scgi"))
    with open(work + "/nginx.conf", "w") as f:
        f.write(f"daemon off;\nworker_processes 1;\npid {work}/nginx.pid;\nerror_log {work}/error.log info;\n"
                f"events {{ worker_connections 256; }}\n"
                f"http {{\n    access_log {work}/default.access.log;\n{temp}    include {work}/stsculpt.conf;\n}}\n")


class Client:
    """HTTPS through the proxy, verifying the test's certificate for `localhost`."""

    def __init__(self, port, cafile):
        self.port = port
        self.context = ssl.create_default_context(cafile=cafile)

    def connection(self):
        return http.client.HTTPSConnection("localhost", self.port, context=self.context, timeout=TIMEOUT)

    def call(self, method, path, token=None, body=None, raw=None):
        c = self.connection()
        headers = {}
        if token:
            headers["Authorization"] = "Bearer " + token
        data = raw if raw is not None else (json.dumps(body) if body is not None else None)
        if data is not None:
            headers["Content-Type"] = "application/json"
        c.request(method, path, body=data, headers=headers)
        r = c.getresponse()
        payload = r.read()
        c.close()
        try:
            return r.status, json.loads(payload) if payload else None
        except ValueError:
            return r.status, payload

    def expect(self, status, method, path, token=None, body=None):
        got, payload = self.call(method, path, token, body)
        if got != status:
            fail(f"{method} {path}: {got}, expected {status}: {payload}")
        return payload


def check_event_stream(client, token, animation):
    """(b): the hello at once, then a revision event for a detection run on another connection,
    while the stream stays open; as EventSource opens it (?token=)."""
    stream = client.connection()
    stream.request("GET", f"/api/v1/animations/{animation}/events?token={token}", headers={"Accept": "text/event-stream"})
    response = stream.getresponse()
    if response.status != 200 or not response.getheader("Content-Type", "").startswith("text/event-stream"):
        fail(f"event stream: {response.status} {response.getheader('Content-Type')}")

    def next_event():
        event = {}
        while True:
            line = response.fp.readline().decode()
            if line == "":
                fail("the event stream ended: " + json.dumps(event))
            if line in ("\n", "\r\n"):
                if "event" in event:
                    return event
                continue
            if line.startswith(":"):
                continue
            key, _, value = line.rstrip("\r\n").partition(": ")
            event[key] = value
    hello = next_event()
    if hello["event"] != "hello":
        fail(f"first event: {hello}")
    revision = json.loads(hello["data"])["revision"]
    answer = client.expect(200, "PUT", f"/api/v1/animations/{animation}/detection", token, {})
    event = next_event()
    if event["event"] != "revision" or json.loads(event["data"])["revision"] != answer["revision"] or answer["revision"] <= revision:
        fail(f"after the detection (revision {answer['revision']}, was {revision}): {event}")
    if response.isclosed():
        fail("the stream closed with its event")
    stream.close()


def main():
    for tool in ("nginx", "openssl"):
        if not shutil.which(tool) and not os.path.exists("/usr/sbin/" + tool):
            fail(tool + " is missing: run deploy/install-deps.sh")
    nginx = shutil.which("nginx") or "/usr/sbin/nginx"
    work = tempfile.mkdtemp(prefix="stsculpt_proxy_")
    # nginx's workers drop to `nobody` when the test runs as root: they must reach the prefix.
    os.chmod(work, 0o755)
    pg_dir = tempfile.mkdtemp(prefix="stsculpt_proxy_pg_")
    cluster, replicas, proxy = None, [], None
    try:
        cluster = Cluster(pg_dir)
        state = os.path.join(work, "state")
        replicas = [Replica("replica-a", work, cluster.uri, state), Replica("replica-b", work, cluster.uri, state)]
        run(["openssl", "req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes", "-days", "2",
             "-subj", "/CN=localhost", "-addext", "subjectAltName=DNS:localhost", "-keyout", work + "/key.pem",
             "-out", work + "/cert.pem"])
        https_port, http_port = free_port(), free_port()
        nginx_config(work, https_port, http_port, replicas)
        # -e: the error log before the configuration is read (the default is /var/log/nginx's).
        options = ["-p", work, "-c", work + "/nginx.conf", "-e", work + "/error.log"]
        run([nginx, "-t"] + options)
        proxy = subprocess.Popen([nginx] + options, stdout=subprocess.DEVNULL,
                                 stderr=open(work + "/nginx.stderr", "w"))
        client = Client(https_port, work + "/cert.pem")

        def proxy_up():
            if proxy.poll() is not None:
                fail("nginx exited: " + open(work + "/error.log").read())
            try:
                return client.call("GET", "/api/v1/health")[0] == 200
            except OSError:
                return False
        wait_for("nginx", proxy_up)

        # (a) Requests pass, over verified TLS; plain HTTP is sent to HTTPS; auth is the server's.
        health = client.expect(200, "GET", "/api/v1/health")
        if health.get("status") != "ok":
            fail(f"health through the proxy: {health}")
        c = http.client.HTTPConnection("127.0.0.1", http_port, timeout=TIMEOUT)
        c.request("GET", "/api/v1/health")
        r = c.getresponse()
        if r.status != 301 or r.getheader("Location") != f"https://127.0.0.1:{https_port}/api/v1/health":
            fail(f"plain HTTP: {r.status} {r.getheader('Location')}")
        c.close()
        client.expect(401, "GET", "/api/v1/me", token="not-a-token")
        if client.expect(200, "GET", "/api/v1/me", token=ADMIN).get("user") is None:
            fail("GET /api/v1/me as admin names no user")
        # Large bodies reach the server: a 2 MiB malformed one gets the server's 400, where nginx's
        # default 1 MiB limit would answer 413.
        status, payload = client.call("POST", "/api/v1/users", ADMIN, raw="x" * (2 << 20))
        if status != 400 or "JSON" not in json.dumps(payload):
            fail(f"a 2 MiB body through the proxy: {status} {payload}")

        # (c) Users, made through the proxy by the admin (the library is shared, so every replica
        # knows them), each with a small animation, until both replicas hold some user's (each
        # user lands on one of two replicas: 40 users all on one is a 2^-39 chance).
        homes = {}  # user -> (token, animation, job, replica index)
        for n in range(40):
            user = client.expect(201, "POST", "/api/v1/users", ADMIN, {"name": f"artist{n}"})
            # The replicas share their sessions (the database), so either could serve the
            # animation: its home is the one the proxy sent the POST to, as its access log shows.
            posts = lambda r: len(re.findall(r" POST /api/v1/animations 202 ", r.text()))
            before = [posts(r) for r in replicas]
            created = client.expect(202, "POST", "/api/v1/animations", user["token"],
                                    {"name": f"plane{n}", "procedural": {"kind": "plane", "size": 1, "resolution": 8, "frames": 4}})
            wait_for("the POST in a replica's log", lambda: sum(posts(r) for r in replicas) > sum(before))
            held = [i for i, r in enumerate(replicas) if posts(r) > before[i]]
            if len(held) != 1:
                fail(f"the POST of animation {created['id']} reached replicas {held}, expected exactly one")
            homes[user["name"]] = (user["token"], created["id"], created["job"], held[0])
            if len({h[3] for h in homes.values()}) == len(replicas):
                break
        if len({h[3] for h in homes.values()}) != len(replicas):
            fail(f"all {len(homes)} users landed on one replica: the proxy does not spread users")

        # Every route of a user's animation and job reaches the replica that holds them, and no
        # other (the event stream below passes its token as ?token=).
        for name, (token, animation, job, home) in homes.items():
            wait_for(f"{animation} to load",
                     lambda: client.expect(200, "GET", f"/api/v1/jobs/{job}", token)["state"] == "done")
            for _ in range(5):
                client.expect(200, "GET", f"/api/v1/animations/{animation}", token)
                client.expect(200, "GET", f"/api/v1/animations/{animation}/pastes", token)
                client.expect(200, "GET", f"/api/v1/animations/{animation}/frames/0", token)
            listed = client.expect(200, "GET", "/api/v1/animations", token)
            if [a["id"] for a in listed] != [animation]:
                fail(f"{name}'s list through the proxy: {listed}, expected only {animation}")
        for i, r in enumerate(replicas):
            log = r.text()
            for name, (token, animation, job, home) in homes.items():
                seen = len(re.findall(rf" /api/v1/animations/{animation}(/\S*)? 2\d\d ", log))
                if (i == home) != (seen > 0):
                    fail(f"{r.name} answered {seen} requests for {animation}, whose home is {replicas[home].name}")

        # (b) An event stream through the proxy.
        try:
            check_event_stream(client, *next(iter(homes.values()))[:2])
        except TimeoutError:
            fail(f"no event through the proxy within {TIMEOUT} s: is the stream buffered?")
        print(f"proxy: {len(homes)} users over {len(replicas)} replicas, each user's requests on one replica; "
              f"event stream unbuffered; TLS verified")
    finally:
        if proxy:
            proxy.send_signal(signal.SIGQUIT)
            try:
                proxy.wait(timeout=TIMEOUT)
            except subprocess.TimeoutExpired:
                proxy.kill()
        codes = [r.stop() for r in replicas]
        if cluster:
            cluster.stop()
        shutil.rmtree(pg_dir, ignore_errors=True)
        shutil.rmtree(work, ignore_errors=True)
    if any(codes):
        fail(f"replicas exited {codes} on SIGTERM, expected 0")


if __name__ == "__main__":
    main()
