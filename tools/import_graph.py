#!/usr/bin/env python3
"""The import graph of each crate's modules, read from the tree: which module names which (`use crate::…`,
`use super::…`, `crate::a::b` paths in code), and the circles in it.

Every `.rs` file under `crates/<name>/src` is one module (`a/b.rs` and `a/b/mod.rs` are `a::b`; `lib.rs`
and `main.rs` the crate root). A path names the longest module prefix that is a file; a name the root
re-exports (`pub use a::X;` in `lib.rs`) is resolved to the module it comes from. The root's own
re-exports and `mod` declarations are no imports, and a module naming itself is no edge; a child naming
its parent (`super::X`) and a parent naming its child (`use child::X`, `child::f()`) are edges like any
other. Comments and string literals are skipped.

Usage: tools/import_graph.py [--crate NAME]... [--edges]
Prints the circles (strongly connected components of more than one module) per crate; exit status 1 if
there is one in a crate given with --strict.
"""

import argparse
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def strip_code(text):
    """The text without comments, string and char literals (replaced by spaces, lines kept)."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif text.startswith("/*", i):
            depth, i = 1, i + 2
            while i < n and depth:
                if text.startswith("/*", i):
                    depth, i = depth + 1, i + 2
                elif text.startswith("*/", i):
                    depth, i = depth - 1, i + 2
                else:
                    i += 1
        elif c == "r" and re.match(r'r#*"', text[i:i + 10]) and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")):
            m = re.match(r'r(#*)"', text[i:])
            end = '"' + m.group(1)
            j = text.find(end, i + len(m.group(0)))
            j = n if j < 0 else j + len(end)
            out.append(" " * 2 + "\n" * text.count("\n", i, j))
            i = j
        elif c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            out.append(" " + "\n" * text.count("\n", i, j))
            i = j + 1
        elif c == "'":
            # a char literal ('a', '\n', '\u{..}'), not a lifetime ('a)
            m = re.match(r"'(\\.[^']*|[^'\\])'", text[i:])
            if m:
                out.append(" ")
                i += len(m.group(0))
            else:
                out.append(c)
                i += 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def module_of(src, f):
    rel = f.relative_to(src).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "mod":
        parts.pop()
    if parts in (["lib"], ["main"]):
        return ()
    return tuple(parts)


def expand_use_tree(tree):
    """`a::{b, c::{d, e}}` → [a::b, a::c::d, a::c::e] (as lists of segments)."""
    tree = re.sub(r"\s+as\s+\w+", "", tree)
    tree = re.sub(r"\s+", "", tree)

    def split_top(s):
        parts, depth, cur = [], 0, ""
        for ch in s:
            if ch == "{":
                depth += 1
            elif ch == "}":
                depth -= 1
            if ch == "," and depth == 0:
                parts.append(cur)
                cur = ""
            else:
                cur += ch
        if cur:
            parts.append(cur)
        return parts

    def walk(s, prefix):
        if "{" in s:
            head, _, rest = s.partition("{")
            inner = rest[: rest.rfind("}")]
            head_segs = [x for x in head.split("::") if x]
            out = []
            for part in split_top(inner):
                out += walk(part, prefix + head_segs)
            return out
        segs = [x for x in s.split("::") if x]
        return [prefix + segs]

    return walk(tree, [])


USE_RE = re.compile(r"\b(pub(?:\([a-z]+\))?\s+)?use\s+([^;]+);")
PATH_RE = re.compile(r"\b(crate|super)((?:::\w+)+)")
CHILD_RE = re.compile(r"(?<![\w:])(\w+)::")


def crate_graph(crate_dir):
    src = crate_dir / "src"
    files = sorted(src.rglob("*.rs"))
    mods = {module_of(src, f): f for f in files}
    # names the root re-exports: name -> module
    reexports = {}
    root_file = mods.get(())
    texts = {m: strip_code(f.read_text(encoding="utf-8")) for m, f in mods.items()}
    if root_file is not None:
        for m in USE_RE.finditer(texts[()]):
            if not m.group(1):
                continue
            for segs in expand_use_tree(m.group(2)):
                segs = [s for s in segs if s not in ("crate", "self")]
                if len(segs) >= 2:
                    target = resolve(mods, tuple(segs[:-1]))
                    if target:
                        reexports[segs[-1]] = target

    def resolve_path(me, segs):
        """The module a path (starting with crate/super/self) names."""
        segs = [s.replace(" ", "") for s in segs]
        if not segs:
            return None
        head, rest = segs[0], segs[1:]
        if head == "crate":
            base = ()
        elif head in ("super", "self"):
            base = me
            while segs and segs[0] in ("super", "self"):
                if segs[0] == "super":
                    base = base[:-1]
                segs = segs[1:]
            rest = segs
        elif tuple(me) + (head,) in mods:
            # a child module named from its parent (`use child::X`, `child::f()`)
            base, rest = tuple(me), segs
        else:
            return None
        full = tuple(base) + tuple(rest)
        target = resolve(mods, full)
        if target == () and rest and base == () and rest[0] in reexports:
            return reexports[rest[0]]
        if target == () and len(full) >= 1 and full[0] in reexports and base == ():
            return reexports[full[0]]
        return target

    edges = {m: set() for m in mods}
    for me, text in texts.items():
        is_root = me == ()
        # module paths inside `#[cfg(test)] mod tests { … }` use super:: relative to the inline module
        used = []
        reexport_spans = []
        for m in USE_RE.finditer(text):
            if is_root and m.group(1):
                reexport_spans.append((m.start(), m.end()))
                continue  # the root's re-exports
            for segs in expand_use_tree(m.group(2)):
                if segs and (segs[0] in ("crate", "super", "self") or tuple(me) + (segs[0],) in mods):
                    used.append((m.start(), segs))
        for m in CHILD_RE.finditer(text):
            if any(a <= m.start() < b for a, b in reexport_spans):
                continue
            if tuple(me) + (m.group(1),) in mods:
                used.append((m.start(), [m.group(1)]))
        for m in PATH_RE.finditer(text):
            if any(a <= m.start() < b for a, b in reexport_spans):
                continue
            segs = [m.group(1)] + [s for s in m.group(2).split("::") if s]
            used.append((m.start(), segs))
        test_spans = [(t.start(), block_end(text, t.end())) for t in re.finditer(r"mod\s+tests\s*\{", text)]
        for pos, segs in used:
            in_test = any(a <= pos < b for a, b in test_spans)
            if in_test and segs[0] == "super":
                segs = ["self"] + segs[1:]  # super of the inline test module is this file
            target = resolve_path(me, segs)
            if target is not None and target != me:
                edges[me].add(target)
    return mods, edges


def block_end(text, start):
    depth = 1
    i = start
    while i < len(text) and depth:
        if text[i] == "{":
            depth += 1
        elif text[i] == "}":
            depth -= 1
        i += 1
    return i


def resolve(mods, full):
    for k in range(len(full), -1, -1):
        if tuple(full[:k]) in mods:
            return tuple(full[:k])
    return None


def sccs(edges):
    index, low, on, stack, out = {}, {}, set(), [], []
    counter = [0]

    def strong(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in edges.get(v, ()):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            out.append(comp)

    sys.setrecursionlimit(10000)
    for v in sorted(edges):
        if v not in index:
            strong(v)
    return [c for c in out if len(c) > 1]


def name(m):
    return "::".join(m) if m else "crate"


def find_cycle(comp, edges):
    """One circle through the component's first module, for the report."""
    comp = set(comp)
    start = min(comp)
    prev = {start: None}
    frontier = [start]
    while frontier:
        nxt = []
        for v in frontier:
            for w in sorted(edges[v]):
                if w == start:
                    path = [v]
                    while prev[path[-1]] is not None:
                        path.append(prev[path[-1]])
                    return [start] + list(reversed(path))[1:] + [start] if len(path) > 1 else [start, v, start]
                if w in comp and w not in prev:
                    prev[w] = v
                    nxt.append(w)
        frontier = nxt
    return [start]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--crate", action="append", help="only this crate (default: every crate)")
    ap.add_argument("--strict", action="append", default=[], help="exit 1 if this crate has a circle")
    ap.add_argument("--edges", action="store_true", help="print every edge too")
    args = ap.parse_args()
    crates = sorted(p for p in (ROOT / "crates").iterdir() if (p / "src").is_dir())
    if args.crate:
        crates = [c for c in crates if c.name in args.crate]
    failed = False
    for c in crates:
        mods, edges = crate_graph(c)
        comps = sccs(edges)
        print(f"{c.name}: {len(mods)} modules, {sum(len(e) for e in edges.values())} imports, "
              f"{len(comps)} circle(s)")
        if args.edges:
            for m in sorted(edges):
                for t in sorted(edges[m]):
                    print(f"  {name(m)} -> {name(t)}")
        for comp in comps:
            cyc = find_cycle(comp, edges)
            print(f"  circle of {len(comp)}: {', '.join(sorted(name(m) for m in comp))}")
            print(f"    e.g. {' -> '.join(name(m) for m in cyc)}")
        if comps and c.name in args.strict:
            failed = True
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
