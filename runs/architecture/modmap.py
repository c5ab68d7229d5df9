#!/usr/bin/env python3
"""Module map of a Rust crate's src/: which top-level module imports which,
and import circles among files. Usage: modmap.py SRC_DIR"""
import os, re, sys, itertools
src = sys.argv[1]
files = {}
for root, _, names in os.walk(src):
    for n in names:
        if n.endswith('.rs'):
            p = os.path.join(root, n)
            rel = os.path.relpath(p, src)
            files[rel] = open(p).read()
def modpath(rel):
    parts = rel[:-3].split('/')
    if parts[-1] == 'mod': parts = parts[:-1]
    if parts == ['lib'] or parts == ['main']: return []
    return parts
mods = {tuple(modpath(r)): r for r in files}
def resolve(path):
    # longest prefix that is a module file
    for k in range(len(path), 0, -1):
        if tuple(path[:k]) in mods: return tuple(path[:k])
    return None
def strip_tests(text):
    i = text.find('#[cfg(test)]')
    text = text if i < 0 else text[:i]
    # doc and plain comments name modules without importing them
    return "\n".join(l for l in text.splitlines() if not l.strip().startswith('//'))
edges = {}
for rel, text in files.items():
    me = tuple(modpath(rel))
    if not me: continue
    text = strip_tests(text)
    deps = set()
    for m in re.finditer(r'crate::([a-z_][a-z0-9_:]*)', text):
        d = resolve(m.group(1).split('::'))
        if d and d != me: deps.add(d)
    for m in re.finditer(r'\bsuper::([a-z_][a-z0-9_:]*)', text):
        parent = list(me[:-1])
        d = resolve(parent + m.group(1).split('::'))
        if d and d != me: deps.add(d)
    for m in re.finditer(r'\buse super::\{([^}]*)\}', text):
        parent = list(me[:-1])
        for name in re.findall(r'([a-z_][a-z0-9_]*)', m.group(1)):
            d = resolve(parent + [name])
            if d and d != me and len(d) > len(parent): deps.add(d)
    edges[me] = deps
# file-level cycles (strongly connected components)
idx = {}; low = {}; st = []; on = set(); sccs = []; c = [0]
def sc(v):
    idx[v] = low[v] = c[0]; c[0] += 1; st.append(v); on.add(v)
    for w in edges.get(v, ()):
        if w not in idx: sc(w); low[v] = min(low[v], low[w])
        elif w in on: low[v] = min(low[v], idx[w])
    if low[v] == idx[v]:
        comp = []
        while True:
            w = st.pop(); on.discard(w); comp.append(w)
            if w == v: break
        if len(comp) > 1: sccs.append(comp)
sys.setrecursionlimit(10000)
for v in list(edges): 
    if v not in idx: sc(v)
print("file-level import circles:", len(sccs))
for comp in sccs:
    print("  ", " <-> ".join(sorted('/'.join(x) for x in comp)))
# top-level module map
top = {}
for v, ds in edges.items():
    for d in ds:
        if v[0] != d[0]: top.setdefault(v[0], set()).add(d[0])
print("top-level module imports:")
for m in sorted(set(v[0] for v in edges)):
    print(f"  {m} -> {', '.join(sorted(top.get(m, ())))}")
