#!/usr/bin/env python3
"""The critter pipeline written the way a competent researcher would with numpy, scipy and
scikit-learn: the baseline that bench/baseline/compare.sh times critter against.

    baseline.py HISTORY.csv [--json OUT.json]

Stages, each timed: load (numpy.loadtxt), pass 1 (scipy cdist cityblock for the pair sums,
numpy.histogram per sensor), metrics, groups (single linkage, automatic threshold by the same
log-width rule as critter), formation (sklearn MDS on d1 of every group of >= 10), pass 2
(motion detectors and amvf per action box, vectorized), SVD (numpy). Prints one line per stage
and writes the groups and times as JSON.
Debian packages: python3-numpy python3-scipy python3-sklearn.
"""
import argparse
import json
import time

import numpy as np
from scipy.cluster.hierarchy import linkage
from scipy.spatial.distance import cdist, squareform
from sklearn.manifold import MDS

BINS = 100
MIN_GROUP = 10
RADIUS = 0.3
BOXES = 11


def timed(times, name, function, *args):
    start = time.perf_counter()
    result = function(*args)
    times[name] = time.perf_counter() - start
    return result


def load(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    senses = [k for k, name in enumerate(header) if name.startswith("s_")]
    actions = [k for k, name in enumerate(header) if name.startswith("a_")]
    return data[:, senses], data[:, actions]


def pass1(s):
    pair_sums = cdist(s.T, s.T, metric="cityblock")
    values = np.stack([np.histogram(s[:, c], bins=BINS, range=(-1, 1))[0] for c in range(s.shape[1])])
    ds = np.diff(s, axis=0)
    deltas = np.stack([np.histogram(ds[:, c], bins=BINS, range=(-2, 2))[0] for c in range(s.shape[1])])
    return pair_sums, values, deltas


def metrics(pair_sums, values, deltas):
    def unit(m):
        top = m.max()
        return m / top if top > 0 else m

    d1 = unit(pair_sums)
    d2 = unit(cdist(values, values, metric="cityblock"))
    d3 = unit(cdist(deltas, deltas, metric="cityblock"))
    return d1, np.sqrt(d1 ** 2 + d2 ** 2 + d3 ** 2)


def groups_at(d, threshold):
    n = d.shape[0]
    parent = list(range(n))

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for i, j in zip(*np.nonzero(d < threshold)):
        parent[find(i)] = find(j)
    out = {}
    for i in range(n):
        out.setdefault(find(i), []).append(i)
    return sorted(out.values())


def grouping(d):
    # Single-linkage merge heights bound the stable intervals; take the widest on a log scale
    # that holds a group of MIN_GROUP or more, short of one group of all.
    n = d.shape[0]
    heights = np.unique(np.concatenate([[0.0], linkage(squareform(d, checks=False), "single")[:, 2], [1.5]]))
    heights = heights[heights <= 1.5]
    best, best_width = None, -1.0
    for lo, hi in zip(heights[:-1], heights[1:]):
        if hi <= lo:
            continue
        groups = groups_at(d, 0.5 * (lo + hi))
        largest = max(len(g) for g in groups)
        if largest < MIN_GROUP or largest == n:
            continue
        width = np.log(hi / lo) if lo > 0 else np.inf
        if width > best_width:
            best, best_width = 0.5 * (lo + hi), width
    threshold = best if best is not None else 0.3
    return threshold, groups_at(d, threshold)


def formation(d1, groups):
    layouts = {}
    for g in groups:
        if len(g) < MIN_GROUP:
            continue
        local = d1[np.ix_(g, g)]
        local = local / local.max()
        xy = MDS(n_components=2, dissimilarity="precomputed", random_state=1, n_init=4,
                 normalized_stress=False).fit_transform(local)
        xy -= xy.mean(axis=0)
        xy /= cdist(xy, xy).max()
        layouts[tuple(g)] = xy
    return layouts


def pass2(s, a, layouts):
    fields = {}
    box = np.zeros(len(a), dtype=np.int64)
    for k in range(a.shape[1]):
        box = box * BOXES + np.clip(((a[:, k] + 1) / 2 * BOXES).astype(np.int64), 0, BOXES - 1)
    for g, xy in layouts.items():
        dist = cdist(xy, xy)
        near = (dist < RADIUS) & (dist > 0)
        weight = np.where(near, 1 / np.where(near, dist, 1), 0)
        weight /= np.maximum(weight.sum(axis=1, keepdims=True), 1e-300)
        unit = (xy[None, :, :] - xy[:, None, :]) / np.where(dist > 0, dist, 1)[:, :, None]
        # In blocks of steps, so that the T x m x m gradients fit in memory.
        sums, counts = {}, {}
        for start in range(0, len(s) - 1, 20000):
            x = s[start:start + 20001, list(g)]
            et = x[1:] - x[:-1]
            ex = 0.5 * ((x[1:, None, :] - x[1:, :, None]) + (x[:-1, None, :] - x[:-1, :, None]))
            ex = ex / np.where(dist > 0, dist, 1)[None]
            v = -et[:, :, None] * ex * weight[None]
            field = np.einsum("tij,ijc->tic", v, unit).reshape(len(et), -1)
            credited = box[start:start + len(et)]
            for b in np.unique(credited):
                rows = field[credited == b]
                sums[int(b)] = sums.get(int(b), 0) + rows.sum(axis=0)
                counts[int(b)] = counts.get(int(b), 0) + len(rows)
        table = {b: sums[b] / counts[b] for b in sums}
        fields[g] = table
    return fields


def svd(fields):
    out = {}
    for g, table in fields.items():
        a = np.stack(list(table.values()))
        a -= a.mean(axis=0)
        out[g] = np.linalg.svd(a, full_matrices=False)[1]
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("history")
    parser.add_argument("--json")
    args = parser.parse_args()
    times = {}
    s, a = timed(times, "load", load, args.history)
    pair_sums, values, deltas = timed(times, "pass 1", pass1, s)
    d1, d = timed(times, "metrics", metrics, pair_sums, values, deltas)
    threshold, groups = timed(times, "groups", grouping, d)
    layouts = timed(times, "formation", formation, d1, groups)
    fields = timed(times, "pass 2", pass2, s, a, layouts)
    spectra = timed(times, "svd", svd, fields)
    times["total"] = sum(times.values())
    for name, seconds in times.items():
        print(f"{name:10s} {seconds:9.3f} s")
    print(f"groups at {threshold:.4f}: {groups}")
    for g, w in spectra.items():
        print(f"sensorium of {len(g)}: variance fractions {np.round(w[:4] ** 2 / (w ** 2).sum(), 3).tolist()}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"times": times, "groups": groups, "threshold": threshold}, f)


if __name__ == "__main__":
    main()
