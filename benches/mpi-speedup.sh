#!/usr/bin/env bash
# The speedup of 2 MPI ranks x 1 thread over 1 rank x 1 thread, end to end, on one short
# search (docs/cluster.md, "Speed, measured"):
#
#     cargo build --release --features mpi
#     benches/mpi-speedup.sh [SCENARIO [POPULATION [GENERATIONS]]]
#
# Defaults: scenarios/ur10.toml (the costliest shipped scenario, about 50 ms a design),
# population 40, 5 generations. It runs `mpirun -n 1` and `mpirun -n 2` with `--threads 1`,
# prints the wall times and their ratio, the CPU seconds of each rank (user + system; on a
# shared machine these change much less with the load than the wall times do) and the
# efficiency they give, and rank 0's account of each rank's work. It fails when the two
# fronts or histories differ by a byte. SERVOPT_BIN picks another binary (built with
# `--features mpi`), MPIRUN_FLAGS adds flags to mpirun.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
scenario=${1:-scenarios/ur10.toml}
population=${2:-40}
generations=${3:-5}
bin=${SERVOPT_BIN:-target/release/servopt}
help=$("$bin" optimize --help)
if ! grep -q -- --rank-timeout <<<"$help"; then
    echo "$bin is not built with MPI: run cargo build --release --features mpi" >&2
    exit 2
fi
flags=(--oversubscribe)
[ "$(id -u)" = 0 ] && flags+=(--allow-run-as-root)
# shellcheck disable=SC2206
flags+=(${MPIRUN_FLAGS:-})
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# run N: the search on N ranks, each rank timed by /usr/bin/time into $tmp/nN.rankR
run() {
    local n=$1 start end
    start=$(date +%s.%N)
    mpirun "${flags[@]}" -n "$n" sh -c \
        'exec /usr/bin/time -f "%U %S" -o "$0.rank${OMPI_COMM_WORLD_RANK:-${PMI_RANK:-0}}" "$@"' \
        "$tmp/n$n" "$bin" optimize "$scenario" --seed 1 --population "$population" \
        --generations "$generations" --threads 1 --out "$tmp/n$n" --force \
        2>"$tmp/n$n.stderr"
    end=$(date +%s.%N)
    echo "$end - $start" | bc -l >"$tmp/n$n.wall"
}

cpu() { awk '{ s += $1 + $2 } END { printf "%.2f", s }' "$@"; }

run 1
run 2
cmp "$tmp/n1/front.csv" "$tmp/n2/front.csv"
cmp "$tmp/n1/history.csv" "$tmp/n2/history.csv"
wall1=$(cat "$tmp/n1.wall")
wall2=$(cat "$tmp/n2.wall")
cpu1=$(cpu "$tmp"/n1.rank*)
cpu2=$(cpu "$tmp"/n2.rank*)
echo "scenario $scenario, population $population, $generations generations, --threads 1"
printf "1 rank : %7.2f s wall, %7.2f CPU s\n" "$wall1" "$cpu1"
printf "2 ranks: %7.2f s wall, %7.2f CPU s (rank 0 %s, rank 1 %s)\n" "$wall2" "$cpu2" \
    "$(cpu "$tmp/n2.rank0")" "$(cpu "$tmp/n2.rank1")"
printf "speedup (wall) %.2fx; CPU efficiency (1-rank CPU / 2-rank CPU) %.0f %%\n" \
    "$(echo "$wall1 / $wall2" | bc -l)" "$(echo "100 * $cpu1 / $cpu2" | bc -l)"
grep -h "ranks' work" "$tmp/n2.stderr" || true
echo "front.csv and history.csv identical on 1 and 2 ranks"
