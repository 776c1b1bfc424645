#!/usr/bin/env python3
"""A ground station in a screen of code: connects to `rafcon serve`, prints live state changes and lets
you start, pause, resume and stop a machine. Survives link loss: it reconnects and resumes from the last
event it saw, so nothing is missed.

    pip install websockets
    python3 monitor.py 'http://127.0.0.1:8766/?token=…' [--machine m1] [--start] [--exit-when-finished]
                       [--answer N]

While it runs, type `start`, `pause`, `resume`, `stop`, `step_into`, `step_over`, `step_out` or
`step_back` (and Enter) to control the machine, and `answer ID N` to answer dialog ID (a question of a
running state, e.g. of the generic dialog libraries) with its option N (0: close it without an answer).
`--answer N` answers every dialog with option N.
"""
import argparse
import asyncio
import itertools
import json
import sys
import urllib.parse

from websockets.asyncio.client import connect  # pip install websockets


def ws_url(url):
    u = urllib.parse.urlparse(url)
    token = urllib.parse.parse_qs(u.query).get("token", [""])[0]
    return f"ws://{u.netloc}/ws?token={urllib.parse.quote(token)}"


def show(event):
    kind = event["kind"]
    if kind == "state_entered":
        print(f"→ {event['path']}  {event['name']}  inputs={json.dumps(event.get('inputs', {}))}")
    elif kind == "state_left":
        o = event.get("outcome") or {}
        print(f"← {event['path']}  outcome={o.get('name')}  outputs={json.dumps(event.get('outputs', {}))}")
    elif kind == "execution_mode":
        print(f"== engine {event['mode']} ({event['mode_number']})")
    elif kind == "log":
        print(f"   [{event['level']}] {event.get('logger')}: {event['message']}")
    elif kind == "dialog":
        d = event["dialog"]
        options = "  ".join(f"{i}) {o}" for i, o in enumerate(d["options"], 1))
        print(f"?? dialog {d['id']} of {d['state_name']}: {d['title'] or d['text']}  {options}"
              f"  (type: answer {d['id']} N)")
    elif kind == "dialog_closed":
        print(f"   dialog {event['id']} {event['reason']}{' by ' + event['by'] if event.get('by') else ''}")
    elif kind == "run_finished":
        o = event.get("outcome") or {}
        print(f"== run finished: {o.get('name')}  outputs={json.dumps(event.get('outputs', {}))}")
    else:
        print(f"   {kind}")


async def session(args, state, commands):
    ids = itertools.count(1)
    async with connect(ws_url(args.url), max_size=None) as ws:
        await ws.send(json.dumps({"id": next(ids), "cmd": "hello", "protocol": 1,
                                  "last_seq": state["seq"], "client": "monitor.py"}))

        async def send_commands():
            while True:
                cmd = await commands.get()
                if isinstance(cmd, str):
                    cmd = {"cmd": cmd, "machine_id": args.machine}
                await ws.send(json.dumps({"id": next(ids), **cmd}))

        sender = asyncio.create_task(send_commands())
        try:
            async for text in ws:
                msg = json.loads(text)
                if msg["type"] == "snapshot":
                    state["seq"] = msg["seq"]
                    for m in msg["machines"]:
                        print(f"== {m['machine_id']}: {m['model']['root']['name']}  engine {m['execution']['mode']}"
                              f"{'  (resynchronised)' if msg['resync'] else ''}")
                    if args.start and not state["started"]:
                        state["started"] = True
                        await commands.put("start")
                elif msg["type"] == "event":
                    state["seq"] = msg["seq"]
                    show(msg["event"])
                    if args.answer is not None and msg["event"]["kind"] == "dialog":
                        await commands.put(answer(msg["event"]["dialog"]["id"], args.answer))
                    if args.exit_when_finished and msg["event"]["kind"] == "run_finished":
                        return True
                elif msg["type"] == "reply" and not msg["ok"]:
                    print(f"!! {msg['error']['code']}: {msg['error']['message']}")
                elif msg["type"] == "lagged":
                    print("!! too slow: a fresh snapshot follows")
        finally:
            sender.cancel()
    return False


CONTROLS = ("start", "pause", "resume", "stop", "step_into", "step_over", "step_out", "step_back")


def answer(dialog_id, n):
    """The `answer_dialog` command: option n counted from 1, 0 closes the dialog without an answer."""
    return {"cmd": "answer_dialog", "dialog_id": dialog_id, "option": n - 1 if n > 0 else None}


async def read_stdin(commands):
    loop = asyncio.get_running_loop()
    while True:
        line = await loop.run_in_executor(None, sys.stdin.readline)
        if not line:
            return
        words = line.split()
        if line.strip() in CONTROLS:
            await commands.put(line.strip())
        elif len(words) == 3 and words[0] == "answer" and words[1].isdigit() and words[2].isdigit():
            await commands.put(answer(int(words[1]), int(words[2])))
        elif line.strip():
            print(f"unknown command {line.strip()!r}; use one of {', '.join(CONTROLS)}", file=sys.stderr)


async def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("url", help="the URL `rafcon serve` printed")
    p.add_argument("--machine", default="m1")
    p.add_argument("--start", action="store_true", help="start the machine after connecting")
    p.add_argument("--exit-when-finished", action="store_true")
    p.add_argument("--answer", type=int, metavar="N", help="answer every dialog with option N (0: close it)")
    args = p.parse_args()
    state = {"seq": None, "started": False}
    commands = asyncio.Queue()
    if sys.stdin.isatty():
        asyncio.create_task(read_stdin(commands))
    while True:
        try:
            if await session(args, state, commands):
                return
        except (OSError, EOFError) as e:
            print(f"!! link lost ({e}); reconnecting from event {state['seq']}")
        except Exception as e:  # websockets' ConnectionClosed and friends
            print(f"!! link lost ({type(e).__name__}); reconnecting from event {state['seq']}")
        await asyncio.sleep(1)


if __name__ == "__main__":
    asyncio.run(main())
