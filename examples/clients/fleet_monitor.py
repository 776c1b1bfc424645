#!/usr/bin/env python3
"""A ground station in a screen of Python, over Zenoh directly (docs/fleet.md).

Connects to a station (or to any Zenoh router the robots reach), watches robots appear and vanish, prints
each robot's state changes as they come and, after a gap in a robot's sequence numbers (a blackout),
fetches the missed events from the robot's cache, so that every event is printed once and in order.

    pip install eclipse-zenoh
    python3 examples/clients/fleet_monitor.py tcp/127.0.0.1:7447 [--robot NAME] [--runs N]

--runs N: exit after N runs have finished (of the robots watched), e.g. in a test.
"""

import argparse
import json
import queue
import sys
import threading

import zenoh


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("endpoint", nargs="+", help="Zenoh endpoints to connect to, e.g. tcp/127.0.0.1:7447")
    ap.add_argument("--robot", default="*", help="watch only this robot")
    ap.add_argument("--runs", type=int, default=0, help="exit after this many finished runs")
    args = ap.parse_args()

    config = zenoh.Config()
    config.insert_json5("mode", '"client"')
    config.insert_json5("connect/endpoints", json.dumps(args.endpoint))
    config.insert_json5("scouting/multicast/enabled", "false")
    session = zenoh.open(config)

    inbox = queue.Queue()  # (robot, message) from Zenoh's threads, handled on this one
    session.declare_subscriber(
        f"rafcon/{args.robot}/*/event",
        lambda s: inbox.put(("event", str(s.key_expr).split("/")[1], s.payload.to_string())),
    )
    session.liveliness().declare_subscriber(
        f"rafcon/{args.robot}/_/alive",
        lambda s: inbox.put(("alive", str(s.key_expr).split("/")[1], s.kind == zenoh.SampleKind.PUT)),
        history=True,
    )

    last = {}  # robot -> the newest seq printed, every one before it printed too
    early = {}  # robot -> {seq: message} that came after a gap
    finished = 0

    def fetch(robot):
        """The robot's cached events after the last printed, page by page."""
        while True:
            after = last.get(robot, 0)
            got = 0
            for reply in session.get(f"rafcon/{robot}/_/events?after={after}", timeout=15):
                if reply.ok is None:
                    continue
                lines = reply.ok.payload.to_string().split("\n")
                header = json.loads(lines[0])
                if header["oldest"] > after + 1:
                    print(f"[{robot}] events {after + 1}..{header['oldest'] - 1} are gone from its cache")
                    last[robot] = header["oldest"] - 1
                for line in lines[1:]:
                    offer(robot, json.loads(line))
                    got += 1
            if got == 0:
                return

    def offer(robot, message):
        nonlocal finished
        seq = message["seq"]
        if seq <= last.get(robot, 0):
            return
        if seq > last.get(robot, 0) + 1:
            early.setdefault(robot, {})[seq] = message
            return
        show(robot, message)
        last[robot] = seq
        pending = early.get(robot, {})
        while last[robot] + 1 in pending:
            show(robot, pending.pop(last[robot] + 1))
            last[robot] += 1

    def show(robot, message):
        nonlocal finished
        e = message["event"]
        kind = e["kind"]
        where = f"[{robot}/{e.get('machine_id', '-')}] #{message['seq']}"
        if kind == "state_entered":
            print(f"{where} → {e['name']} ({e['path']})")
        elif kind == "state_left":
            print(f"{where} ← {e['path']}: {e['outcome']['name']}")
        elif kind == "execution_mode":
            print(f"{where} mode {e['mode']}")
        elif kind == "run_finished":
            print(f"{where} run finished: {e['outcome']['name']} outputs={json.dumps(e['outputs'])}")
            finished += 1
        elif kind == "log":
            print(f"{where} {e['level']} {e['message']}")
        sys.stdout.flush()

    while args.runs == 0 or finished < args.runs:
        try:
            what, robot, body = inbox.get(timeout=1.0)
        except queue.Empty:
            for robot in list(last):
                fetch(robot)  # a blackout after which nothing new came: ask anyway
            continue
        if what == "alive":
            print(f"[{robot}] {'online' if body else 'offline'}")
            if body:
                fetch(robot)
        else:
            offer(robot, json.loads(body))
            if early.get(robot):
                fetch(robot)
    session.close()


if __name__ == "__main__":
    main()
