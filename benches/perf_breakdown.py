#!/usr/bin/env python
"""Attribute the samples of a `perf record --call-graph dwarf` profile of pfcs to phases.

    python benches/perf_breakdown.py bench-results/perf-sse.data [...]

(`python benches/harness.py --profile` records bench-results/perf-{sse,cos}.data: 20 calls
of pfcs.segment at T=1e6, d=3, M=5, t=2000, RAYON_NUM_THREADS=1.)

The core's hot loops are inlined into rayon's `bridge_producer_consumer::helper`, one
instance per parallel loop, so phases are told apart by their call stacks: a sample is
  * FFT forward / FFT inverse     if realfft's RealToComplex / ComplexToReal is on the stack,
  * "block loop (own code)"       if its leaf is the helper instance that also calls realfft
                                  (overlap-save: filling the block's columns, windowed
                                  energies, the spectral multiply-add, the post-processing),
  * another helper instance       the other parallel loops (sliding max Q, fill/argmax, the
                                  sub-task spectra); identified by the callees they show,
  * named pfcs_core functions     by name (segments = runs, curves = finiteness check, ...),
  * kernel page faults            first touch of fresh allocations (Q, curves, labels),
  * Python                        interpreter frames (includes imports and data generation of
                                  the profiled worker; these are subtracted as "outside
                                  pfcs.segment").
"""
import collections
import re
import subprocess
import sys


def samples(path):
    out = subprocess.run(["perf", "script", "-i", path, "-F", "ip,sym,dso"], capture_output=True, text=True).stdout
    cur = []
    for line in out.splitlines():
        if not line.strip():
            if cur:
                yield cur
            cur = []
            continue
        m = re.match(r"\s*([0-9a-f]+)\s+(.*?)\s+\((.*)\)\s*$", line)
        if m:
            cur.append((int(m.group(1), 16), m.group(2), m.group(3)))
    if cur:
        yield cur


def classify(stack, fft_helpers):
    syms = [s for _, s, _ in stack]
    leaf_ip, leaf, leaf_dso = stack[0]
    in_segment = any("_pfcs::segment" in s or "pfcs_core" in s or "rayon" in s for s in syms)
    if any("RealToComplex" in s for s in syms):
        return "FFT forward (realfft/rustfft)"
    if any("ComplexToReal" in s for s in syms):
        return "FFT inverse (realfft/rustfft)"
    if not in_segment:
        return "outside pfcs.segment (Python, imports, data generation)"
    if "[kernel" in leaf_dso or leaf_dso.startswith("[k"):
        return "kernel (page faults on fresh allocations, etc.)"
    if "bridge_producer_consumer::helper" in leaf:
        key = leaf_ip
        return ("helper", key)
    for name in ("segments", "Segmenter::curves", "validate", "score_matrix", "fill", "gaps", "covering_max"):
        if name in leaf:
            return f"pfcs_core {name}"
    if "memset" in leaf or "memmove" in leaf or "memcpy" in leaf:
        return "memset/memcpy (zeroing / copying buffers)"
    if "libpython" in leaf_dso or "Py" in leaf:
        return "Python (binding, Segment tuples)"
    return f"other: {leaf[:60]}"


def main(paths):
    for path in paths:
        stacks = list(samples(path))
        # Helper instances are told apart by the 4 KiB page of their frame's address, and
        # named by the callees seen below them.
        cats = collections.Counter()
        helper_children = collections.defaultdict(collections.Counter)
        for st in stacks:
            for idx, (ip, s, d) in enumerate(st):
                if "bridge_producer_consumer::helper" in s:
                    if idx > 0:
                        helper_children[ip >> 12][st[idx - 1][1][:70]] += 1
                    break
        fft_pages = {k for k, c in helper_children.items() if any("realfft" in n or "RealToComplex" in n or
                                                                   "ComplexToReal" in n or "rustfft" in n for n in c)}
        for st in stacks:
            c = classify(st, fft_pages)
            if isinstance(c, tuple):
                c = "helper@%x%s" % (c[1] & ~0xfff, " (calls realfft: block loop)" if c[1] >> 12 in fft_pages else "")
            cats[c] += 1
        total = sum(cats.values())
        inside = total - cats.get("outside pfcs.segment (Python, imports, data generation)", 0)
        print(f"\n{path}: {total} samples, {inside} inside pfcs.segment")
        for k, v in cats.most_common():
            of_seg = "" if k.startswith("outside") else f"{100 * v / max(inside, 1):5.1f}%"
            print(f"  {100 * v / total:5.1f}% of all  {of_seg:>6} of segment  {k}")
        print("  helper instances' callees (by 4 KiB page of the helper frame):")
        for k, c in sorted(helper_children.items(), key=lambda kv: -sum(kv[1].values()))[:8]:
            print(f"    page {k << 12:x}: " + "; ".join(f"{n} x{v}" for n, v in c.most_common(4)))


if __name__ == "__main__":
    main(sys.argv[1:] or ["bench-results/perf-sse.data"])
