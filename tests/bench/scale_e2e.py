#!/usr/bin/env python3
"""Production-scale end-to-end run over REST (issue: 1M-vertex frames, hundreds of frames, bounded
memory): makes a long sequence of subdivided splash-flip-64 frames with `stsculpt generate
subdivided` (hard links, so the disk holds the distinct frames only), starts the server with a
memory budget, and times load, detection, a copy (the longest feature of at most --clip-frames frames), three pastes, one pass over every frame as the
browser streams it while playing (level-of-detail proxies of the edited frames) and a gamma-only
change at a playhead (the time until its 25 frames are served, then the whole change), sampling the server's resident set all along.

    tests/bench/scale_e2e.py --frames 300 --memory-budget 3G [--distinct 4] [--levels 2] [--source splash-flip-64]

Needs ../shared/data/<source> and a built tree (build/bin). Prints one JSON object.
"""
import argparse
import json
import os
import secrets
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request
from concurrent.futures import ThreadPoolExecutor

root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--source", default="splash-flip-64", help="the sequence under ../shared/data whose frames are subdivided")
    ap.add_argument("--distinct", type=int, default=4, help="distinct source frames (the source's frames 20 on)")
    ap.add_argument("--levels", type=int, default=2)
    ap.add_argument("--memory-budget", default="3G")
    ap.add_argument("--clip-frames", type=int, default=40, help="copy the longest feature of at most this many frames")
    ap.add_argument("--lod", type=int, default=100000, help="triangle budget of the streamed proxies")
    ap.add_argument("--shared", default=os.path.join(root, "..", "shared"))
    ap.add_argument("--work", default=None, help="folder for the data and the state (default: a temporary one)")
    ap.add_argument("--keep", action="store_true", help="keep the work folder")
    ap.add_argument("--huge-pages", action=argparse.BooleanOptionalAction, default=True,
                    help="run the server with glibc.malloc.hugetlb=1, as deploy/systemd does")
    a = ap.parse_args()

    source = os.path.join(a.shared, "data", a.source)
    if not os.path.isdir(source):
        sys.exit("skipped: needs " + source)
    work = a.work or tempfile.mkdtemp(prefix="stsculpt-scale-")
    try:
        report = run(a, source, work)
    finally:
        if not a.keep and not a.work:
            shutil.rmtree(work, ignore_errors=True)
    print(json.dumps(report, indent=2))


def run(a, source, work):
    report = {"frames": a.frames, "memory_budget": a.memory_budget, "huge_pages": a.huge_pages}
    frames = sorted(f for f in os.listdir(source) if f.endswith((".ply", ".obj", ".bobj.gz")))
    picked = os.path.join(work, "picked")
    os.makedirs(picked, exist_ok=True)
    for k, f in enumerate(frames[20:20 + a.distinct]):
        ext = f[f.index("."):]
        dst = os.path.join(picked, "frame_%04d%s" % (k, ext))
        if not os.path.exists(dst):
            os.symlink(os.path.join(source, f), dst)
    data = os.path.join(work, "data")
    big = os.path.join(data, "big")
    if not os.path.isdir(big):
        t0 = time.time()
        out = subprocess.run([os.path.join(root, "build/bin/stsculpt"), "generate", "subdivided", "--source", picked,
                              "--levels", str(a.levels), "--frames", str(a.frames), "--out", big, "--json"],
                             check=True, capture_output=True, text=True).stdout
        g = json.loads(out)
        report["generate_s"] = round(time.time() - t0, 1)
        report["vertices_per_frame"] = g["vertices"]
    state = os.path.join(work, "state")
    shutil.rmtree(state, ignore_errors=True)
    os.makedirs(state)
    token = secrets.token_hex(16)
    server = subprocess.Popen([os.path.join(root, "build/bin/stsculpt-server"), "--host", "127.0.0.1", "--port", "0",
                               "--data-root", data, "--state-dir", state, "--admin-token", token,
                               "--memory-budget", a.memory_budget, "--max-source-bytes", "1T"],
                              stderr=subprocess.PIPE, text=True,
                              env=dict(os.environ, GLIBC_TUNABLES="glibc.malloc.hugetlb=1") if a.huge_pages else None)
    url = None
    for line in server.stderr:
        if "listening on " in line:
            url = line.split("listening on ")[1].strip().rstrip("/")
            break
    threading.Thread(target=lambda: [None for _ in server.stderr], daemon=True).start()
    peak = {"rss": 0, "phase": {}}
    phase = ["load"]
    stop = threading.Event()

    def sample():
        while not stop.is_set():
            try:
                with open("/proc/%d/status" % server.pid) as s:
                    for line in s:
                        if line.startswith("VmRSS:"):
                            kib = int(line.split()[1])
                            peak["rss"] = max(peak["rss"], kib)
                            peak["phase"][phase[0]] = max(peak["phase"].get(phase[0], 0), kib)
            except OSError:
                return
            time.sleep(0.2)

    threading.Thread(target=sample, daemon=True).start()

    def api(method, route, body=None, raw=False):
        req = urllib.request.Request(url + "/api/v1" + route, method=method,
                                     data=None if body is None else json.dumps(body).encode(),
                                     headers={"Authorization": "Bearer " + token, "Content-Type": "application/json"})
        with urllib.request.urlopen(req, timeout=600) as r:
            payload = r.read()
            return r.status, (payload if raw else json.loads(payload or b"null"))

    def wait(status, body):
        if status != 202:
            return body
        while True:
            _, j = api("GET", "/jobs/" + body["job"])
            if j["state"] in ("done", "failed", "cancelled"):
                if j["state"] != "done":
                    raise RuntimeError("job %s: %s" % (j["state"], j["error"]))
                return j["result"]
            time.sleep(0.2)

    def timed(name, f):
        phase[0] = name
        t0 = time.time()
        result = f()
        report[name + "_s"] = round(time.time() - t0, 2)
        return result

    try:
        anim = timed("load", lambda: wait(*api("POST", "/animations", {"source": "big"})))["animation"]
        timed("detect", lambda: wait(*api("PUT", "/animations/%s/detection" % anim, {})))
        _, features = api("GET", "/animations/%s/features" % anim)
        short = [f for f in features if f["end"] - f["start"] < a.clip_frames] or features
        longest = max(short, key=lambda f: f["end"] - f["start"])
        report["copied_feature_frames"] = longest["end"] - longest["start"] + 1
        clip = timed("copy", lambda: api("POST", "/clips", {"animation": anim, "features": [longest["id"]]})[1])["id"]
        for k, start in enumerate((10, a.frames // 3, 2 * a.frames // 3)):
            timed("paste%d" % k, lambda: api("POST", "/animations/%s/pastes" % anim,
                                             {"clip": clip, "start_frame": start, "position": [0.05 * k, 0, 0]}))

        def frame(t):
            t0 = time.time()
            api("GET", "/animations/%s/frames/%d?lod=%d" % (anim, t, a.lod), raw=True)
            return time.time() - t0

        def stream():
            with ThreadPoolExecutor(2) as pool:
                return sorted(pool.map(frame, range(a.frames)))

        times = timed("stream", stream)
        report["stream_frame_ms_p50_p99"] = [round(1000 * times[len(times) // 2]), round(1000 * times[int(len(times) * 0.99)])]
        # The artist looks at the middle of the sequence with the colour map on (the window's
        # frames with their attributes), then moves the gamma slider: the window around the
        # playhead is answered first, the rest follows in the background.
        playhead = a.frames // 2
        window = [t for t in range(playhead - 12, playhead + 13) if 0 <= t < a.frames]
        attributes = "attributes=curvature,region,feature&lod=%d" % a.lod
        timed("look", lambda: [api("GET", "/animations/%s/frames/%d?%s" % (anim, t, attributes), raw=True) for t in window])

        def gamma_change():
            t0 = time.time()
            status, body = api("PUT", "/animations/%s/detection?playhead=%d" % (anim, playhead), {"gamma": 30})
            report["gamma_window_ready_ms"] = round(1000 * (time.time() - t0))
            report["gamma_window_frames"] = len(body.get("ready_frames", []))
            if body.get("ready_frames"):
                t1 = time.time()
                api("GET", "/animations/%s/frames/%d?attributes=curvature,region&lod=%d" % (anim, playhead, a.lod), raw=True)
                report["gamma_window_frame_ms"] = round(1000 * (time.time() - t1))
            return wait(status, body)

        timed("gamma_change", gamma_change)
        _, memory = api("GET", "/memory")
        report["memory_parts"] = {k: v.get("bytes") for k, v in memory["parts"].items() if isinstance(v, dict)}
    finally:
        stop.set()
        time.sleep(0.3)
        with open("/proc/%d/status" % server.pid) as s:
            for line in s:
                if line.startswith("VmHWM:"):
                    report["rss_peak_mib"] = int(line.split()[1]) // 1024
        report["rss_peak_by_phase_mib"] = {k: v // 1024 for k, v in peak["phase"].items()}
        server.terminate()
        server.wait(timeout=30)
    return report


if __name__ == "__main__":
    main()
