#!/usr/bin/env python3
"""Replays the designs of an MPI run through the ways of dealing a batch (docs/cluster.md).

    SERVOPT_RANK_TRACE=trace.txt mpirun -n 2 servopt optimize ... --threads 1
    benches/mpi-replay.py trace.txt [WORKERS [LATENCY_S]]

The trace holds each design's measured cost in CPU seconds, which the load of a shared
machine changes little. This script deals every traced batch again to WORKERS equally fast
one-thread workers (default 2; the first, rank 0's own thread, takes chunks at once, the
others LATENCY_S later, default 0.5 ms) and prints each batch's makespan under

- guided: chunks of half of what remains over the workers, in the batch's order;
- first-one: the same, with one design per chunk while no cost is known (the first batch);
- costliest-first: servopt's dealing, costliest predicted first, chunks cut in predicted
  seconds (the first batch as first-one);
- oracle: costliest-first with the measured costs as predictions (the best this can do).

It models leader.rs's Queue; it does not model the engine or the run files.
"""
import collections
import heapq
import math
import sys

CHUNK_COST = 0.002  # leader.rs


def dealer(n, workers, weights, first_one):
    """take() of leader.rs's Queue: the next chunk's range, or None."""
    state = {"next": 0, "left": sum(weights) if weights else 0.0}
    total = state["left"]

    def take():
        start, remaining = state["next"], n - state["next"]
        if remaining == 0:
            return None
        if weights is None:
            size = 1 if first_one else -(-remaining // (2 * workers))
        else:
            target = max(0.5 * state["left"] / workers, min(CHUNK_COST, total / workers))
            size, s = 0, 0.0
            for w in weights[start:]:
                if size >= 1 and s + w > target:
                    break
                s, size = s + w, size + 1
        size = min(max(size, 1), remaining)
        state["next"] = start + size
        if weights:
            state["left"] -= sum(weights[start : start + size])
        return start, start + size

    return take


def makespan(costs, take, workers, latency):
    free = [(0.0 if w == 0 else latency, w) for w in range(workers)]
    heapq.heapify(free)
    while True:
        t, w = heapq.heappop(free)
        chunk = take()
        if chunk is None:
            return max([t] + [f for f, _ in free])
        busy = sum(costs[chunk[0] : chunk[1]])
        heapq.heappush(free, (t + busy + (latency if w else 0.0), w))


def main():
    path = sys.argv[1]
    workers = int(sys.argv[2]) if len(sys.argv) > 2 else 2
    latency = float(sys.argv[3]) if len(sys.argv) > 3 else 0.0005
    batches = collections.defaultdict(list)
    for line in open(path):
        if line.startswith("design "):
            _, gen, _, index, predicted, cost = line.split()
            batches[int(gen)].append((int(index), float(predicted), float(cost)))
    totals = collections.Counter()
    for gen, designs in sorted(batches.items()):
        designs.sort()
        costs = [c for _, _, c in designs]
        preds = [p for _, p, _ in designs]
        n = len(costs)
        known = [p for p in preds if not math.isnan(p)]
        row = {
            "ideal": sum(costs) / workers,
            "guided": makespan(costs, dealer(n, workers, None, False), workers, latency),
            "first-one": makespan(
                costs, dealer(n, workers, None, not known), workers, latency
            ),
        }
        if known:
            mean = sum(known) / len(known)
            filled = [p if not math.isnan(p) else mean for p in preds]
            order = sorted(range(n), key=lambda i: -filled[i])
            dealt = [costs[i] for i in order]
            weights = [filled[i] for i in order]
            row["costliest-first"] = makespan(
                dealt, dealer(n, workers, weights, False), workers, latency
            )
            best = sorted(costs, reverse=True)
            row["oracle"] = makespan(best, dealer(n, workers, best, False), workers, latency)
        else:
            row["costliest-first"] = row["first-one"]
            row["oracle"] = row["first-one"]
        totals.update(row)
        cells = ", ".join(f"{k} {v:.3f}" for k, v in row.items())
        print(f"batch {gen}: {n} designs, longest {max(costs):.3f} s; {cells}")
    cells = ", ".join(f"{k} {v:.2f}" for k, v in totals.items())
    print(f"all batches, {workers} workers: {cells} s")


if __name__ == "__main__":
    main()
