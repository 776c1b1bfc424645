#!/usr/bin/env python3
"""The fleet's benchmarks (docs/benchmarks.md, "Fleet"): a robot running a machine with 0, 1 or 3 stations
subscribed on loopback. Prints, per setting, the run's time on the robot (`exec_s` of its `run_finished`), the
events, and how long from the start until every station held all of them (events per second from the robot
to the stations). With 0 stations the robot is in the fleet but nobody listens: a station started after the
run fetches its events from the robot's cache.

    python3 bench/fleet_bench.py target/debug/rafcon MACHINE_DIR [--repeat N]
"""

import argparse
import json
import os
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request

TOKEN = "fleet-bench-editor-token-0001"


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def spawn(cmd, prefix):
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, stdin=subprocess.DEVNULL, text=True)
    line = p.stdout.readline().strip()
    assert line.startswith(prefix), line
    return p, line[len(prefix):].split("/?")[0]


def call(url, path, body=None):
    req = urllib.request.Request(url + path, data=None if body is None else json.dumps(body).encode(),
                                 headers={"Authorization": "Bearer " + TOKEN})
    with urllib.request.urlopen(req, timeout=120) as r:
        return r.read().decode()


def once(rafcon, machine, stations):
    procs = []
    try:
        ports = [free_port() for _ in range(max(stations, 1))]
        urls = []

        def station(i, port):
            extra = ["--fleet-connect", f"tcp/127.0.0.1:{ports[0]}"] if i else []
            p, url = spawn([rafcon, "station", "--bind", "127.0.0.1:0", "--token", TOKEN,
                            "--fleet-listen", f"tcp/127.0.0.1:{port}", *extra], "rafcon station: listening on ")
            procs.append(p)
            urls.append(url)

        for i in range(stations):
            station(i, ports[i])
        fleet = ["--robot", "bench", "--fleet-connect", f"tcp/127.0.0.1:{ports[0]}"]
        p, robot = spawn([rafcon, "serve", machine, "--bind", "127.0.0.1:0", "--token", TOKEN, *fleet],
                         "rafcon serve: listening on ")
        procs.append(p)
        for url in urls:
            while not any(r["online"] for r in json.loads(call(url, "/api/fleet"))["robots"]):
                time.sleep(0.1)
        t0 = time.time()
        call(robot, "/api/command", {"cmd": "start", "machine_id": "m1"})
        while True:
            runs = json.loads(call(robot, "/api/command", {"cmd": "list_runs", "machine_id": "m1"}))["result"]["runs"]
            if runs and runs[-1]["outcome"]:
                break
            time.sleep(0.05)
        # The server's forwarder (below the engine's priority) may still be turning the run's events into
        # protocol events: the run's last event is in once the sequence number stands still for a second.
        seq, still = -1, time.time()
        while time.time() - still < 1.0:
            now = json.loads(call(robot, "/api/command", {"cmd": "ping"}))["result"]["seq"]
            if now != seq:
                seq, still = now, time.time()
            time.sleep(0.05)
        if not stations:
            station(0, ports[0])
        for url in urls:
            while True:
                robots = json.loads(call(url, "/api/fleet"))["robots"]
                if robots and robots[0]["last_seq"] >= seq:
                    break
                time.sleep(0.02)
        all_held = time.time() - t0
        events = [json.loads(line) for line in call(urls[0], "/api/fleet/bench/events?after=0").splitlines()]
        exec_s = next(e["event"]["exec_s"] for e in events if e["event"]["kind"] == "run_finished")
        return exec_s, seq, all_held
    finally:
        for p in procs:
            p.kill()
            p.wait()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("rafcon")
    ap.add_argument("machine")
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    for stations in (0, 1, 3):
        results = sorted(once(a.rafcon, a.machine, stations) for _ in range(a.repeat))
        run_s = [r[0] for r in results]
        line = {"stations": stations, "run_s_min": round(run_s[0], 3), "run_s_median": round(run_s[len(run_s) // 2], 3),
                "events": results[0][1]}
        held = sorted(r[2] for r in results)
        line["all_held_s_median"] = round(held[len(held) // 2], 3)
        line["events_per_s"] = round(results[0][1] / held[len(held) // 2])
        print(json.dumps(line))
        sys.stdout.flush()


if __name__ == "__main__":
    main()
