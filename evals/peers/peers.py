"""Peers for `xmmm bench retrieval --peers`: hnswlib and FAISS (HNSW and flat) on the vectors,
queries and ground truth that the Rust benchmark exported (inner-product search).

Usage: peers.py DIR EF[,EF...] M EF_CONSTRUCTION
Reads DIR/base.npy (n x d f32), DIR/queries.npy (m x d f32), DIR/truth_ids.npy (m x 10 i64),
DIR/truth_sims.npy (m x 10 f32), DIR/probes.npy (p i64); writes DIR/peers.json, a list of rows
with the same fields as the Rust AnnRow. Recall is tie-aware like the Rust side: a returned
id counts when it is in the exact top-10 or its inner product is at least the 10th exact one.
"""
import json
import os
import sys
import time

import numpy as np


def rss():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096


def recall(base, queries, ids, tids, tsims):
    total = 0.0
    for q, got, t_ids, t_sims in zip(queries, ids, tids, tsims):
        kth = t_sims[-1]
        hits = 0
        seen = set()
        for i in got[:10]:
            if i < 0 or i in seen:
                continue
            seen.add(int(i))
            if i in t_ids or float(base[i] @ q) >= kth - 1e-6:
                hits += 1
        total += min(hits, 10) / 10.0
    return total / len(queries)


def self_reach(base, probes, search):
    ok = 0
    for j in probes:
        v = base[j]
        own = float(v @ v)
        got = search(v[None, :])
        if any(i == j or (i >= 0 and float(base[i] @ v) >= own - 1e-6) for i in got[:10]):
            ok += 1
    return ok / max(len(probes), 1)


def timed(queries, search_one):
    lat = []
    for q in queries:
        t = time.perf_counter()
        search_one(q[None, :])
        lat.append((time.perf_counter() - t) * 1e6)
    lat = np.array(lat)
    return float(np.percentile(lat, 50)), float(np.percentile(lat, 99)), len(lat) / (lat.sum() / 1e6)


def row(n, lib, ef, rec, p50, p99, qps1, qpsall, build, bpp, reach):
    return dict(size=n, lib=lib, ef=ef, recall10=rec, p50_us=p50, p99_us=p99, qps_one=qps1,
                qps_all=qpsall, build_s=build, bytes_per_point=bpp, self_reach=reach)


def main():
    d, efs, m, efc = sys.argv[1], [int(x) for x in sys.argv[2].split(",")], int(sys.argv[3]), int(sys.argv[4])
    base = np.load(os.path.join(d, "base.npy"))
    queries = np.load(os.path.join(d, "queries.npy"))
    tids = np.load(os.path.join(d, "truth_ids.npy"))
    tsims = np.load(os.path.join(d, "truth_sims.npy"))
    probes = np.load(os.path.join(d, "probes.npy"))
    n, dim = base.shape
    threads = os.cpu_count() or 1
    rows = []

    import hnswlib
    r0 = rss()
    t = time.perf_counter()
    idx = hnswlib.Index(space="ip", dim=dim)
    idx.init_index(max_elements=n, ef_construction=efc, M=m, random_seed=1)
    idx.add_items(base, np.arange(n), num_threads=threads)
    build = time.perf_counter() - t
    bpp = (rss() - r0) / n
    for ef in efs:
        idx.set_ef(max(ef, 10))
        one = lambda q: idx.knn_query(q, k=10, num_threads=1)[0][0]
        p50, p99, qps1 = timed(queries, one)
        t = time.perf_counter()
        ids = idx.knn_query(queries, k=10, num_threads=threads)[0]
        qpsall = len(queries) / (time.perf_counter() - t)
        rows.append(row(n, "hnswlib", ef, recall(base, queries, ids, tids, tsims), p50, p99, qps1, qpsall,
                        build, bpp, self_reach(base, probes, one)))
    del idx

    import faiss
    faiss.omp_set_num_threads(threads)
    r0 = rss()
    t = time.perf_counter()
    fi = faiss.IndexHNSWFlat(dim, m, faiss.METRIC_INNER_PRODUCT)
    fi.hnsw.efConstruction = efc
    fi.add(base)
    build = time.perf_counter() - t
    bpp = (rss() - r0) / n
    for ef in efs:
        fi.hnsw.efSearch = max(ef, 10)
        faiss.omp_set_num_threads(1)
        one = lambda q: fi.search(q, 10)[1][0]
        p50, p99, qps1 = timed(queries, one)
        reach = self_reach(base, probes, one)
        faiss.omp_set_num_threads(threads)
        t = time.perf_counter()
        ids = fi.search(queries, 10)[1]
        qpsall = len(queries) / (time.perf_counter() - t)
        rows.append(row(n, "faiss-hnsw", ef, recall(base, queries, ids, tids, tsims), p50, p99, qps1, qpsall,
                        build, bpp, reach))
    del fi

    r0 = rss()
    t = time.perf_counter()
    ff = faiss.IndexFlatIP(dim)
    ff.add(base)
    build = time.perf_counter() - t
    bpp = (rss() - r0) / n
    faiss.omp_set_num_threads(1)
    one = lambda q: ff.search(q, 10)[1][0]
    p50, p99, qps1 = timed(queries[: min(len(queries), 100)], one)
    reach = self_reach(base, probes[:50], one)
    faiss.omp_set_num_threads(threads)
    t = time.perf_counter()
    ids = ff.search(queries, 10)[1]
    qpsall = len(queries) / (time.perf_counter() - t)
    rows.append(row(n, "faiss-flat", 0, recall(base, queries, ids, tids, tsims), p50, p99, qps1, qpsall,
                    build, bpp, reach))

    with open(os.path.join(d, "peers.json"), "w") as f:
        json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
