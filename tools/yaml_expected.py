#!/usr/bin/env python3
"""What PyYAML's yaml.safe_load (RAFCON's config reader) makes of each case of
crates/rafcon-format/tests/data/yaml/cases.txt, written as expected.json beside it; the Rust test
`yaml_like_pyyaml` reads the cases with rafcon-rs's reader and compares.

    python tools/yaml_expected.py          # rewrite expected.json
    python tools/yaml_expected.py --check  # exit 1 if expected.json is not what this PyYAML says

Run it with a Python that has PyYAML (RAFCON's venv has it). Cases are separated by `#### NAME` lines.
"""
import base64
import datetime
import json
import math
import pathlib
import sys

import yaml

HERE = pathlib.Path(__file__).resolve().parent.parent / "crates/rafcon-format/tests/data/yaml"


def cases(text):
    name, lines, out = None, [], []
    for line in text.split("\n"):
        if line.startswith("#### "):
            if name is not None:
                out.append((name, "\n".join(lines)))
            name, lines = line[5:].strip(), []
        else:
            lines.append(line)
    if name is not None:
        out.append((name, "\n".join(lines)))
    return out


def encode(v):
    """The canonical form both sides write: JSON with the YAML type of every scalar spelled out."""
    if v is None or isinstance(v, bool) or isinstance(v, str):
        return v
    if isinstance(v, int):
        return {"int": str(v)}
    if isinstance(v, float):
        return {"float": "nan" if math.isnan(v) else repr(v)}
    if isinstance(v, (datetime.date, datetime.datetime)):
        return {"timestamp": None}
    if isinstance(v, bytes):
        return {"binary": base64.b64encode(v).decode()}
    if isinstance(v, list):
        return [encode(x) for x in v]
    if isinstance(v, dict):
        return {"map": [[encode(k), encode(x)] for k, x in v.items()]}
    raise TypeError(type(v))


def expected():
    result = {}
    for name, text in cases((HERE / "cases.txt").read_text(encoding="utf-8")):
        try:
            result[name] = {"value": encode(yaml.safe_load(text))}
        except Exception:  # PyYAML raises ValueError for `!!int xyz`: for us an error too
            result[name] = {"error": True}
    return result


def main():
    now = json.dumps(expected(), indent=1, ensure_ascii=False, sort_keys=True) + "\n"
    target = HERE / "expected.json"
    if "--check" in sys.argv:
        if target.read_text(encoding="utf-8") != now:
            print(f"{target} differs from what PyYAML {yaml.__version__} reads; rerun without --check")
            return 1
        print(f"{target}: as PyYAML {yaml.__version__} reads the cases")
        return 0
    target.write_text(now, encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
