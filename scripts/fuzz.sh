#!/usr/bin/env bash
# Runs every cargo-fuzz target (fuzz/fuzz_targets) for SECONDS each and prints, per target, the
# executions, executions per second, the time 1 000 000 executions take at that rate, and the
# crashes found (saved by libFuzzer under fuzz/artifacts/TARGET/).
#
#   scripts/fuzz.sh SECONDS [TARGET...]     # default: every target
#
# Needs a nightly toolchain and cargo-fuzz (`cargo install cargo-fuzz`). Seeds come from the
# corpus (PUPPETRY_CORPUS, default ../shared/mocap beside the repository) and assets/, copied at
# run time into fuzz/seeds/ (ignored, never committed): BVH and AMC files cut to their first
# frames (with the frame count rewritten, so they stay valid), ASF, glTF and C3D files whole,
# and a small TRC written here. libFuzzer's working corpus is fuzz/corpus/ (ignored too).
# Built with debug assertions (overflow checks) and without a sanitizer: the crates forbid
# unsafe code, so ASan would only slow the search.
set -euo pipefail

usage() { echo "usage: scripts/fuzz.sh SECONDS [TARGET...]" >&2; exit 2; }
[[ $# -ge 1 && $1 =~ ^[0-9]+$ && $1 -gt 0 ]] || usage
seconds=$1
shift
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
targets=("$@")
if [[ ${#targets[@]} -eq 0 ]]; then
    targets=(bvh asf amc gltf c3d trc track)
fi
corpus=${PUPPETRY_CORPUS:-../shared/mocap}
[[ $corpus = /* ]] || corpus="$root/$corpus"
if [[ ! -d $corpus ]]; then
    echo "error: $corpus: corpus folder not found (set PUPPETRY_CORPUS)" >&2
    exit 2
fi
# Frames kept per BVH or AMC seed.
seed_frames=20
seeds=fuzz/seeds
rm -rf "$seeds"
mkdir -p "$seeds"/{bvh,asf,amc,gltf,c3d,trc,track} fuzz/logs

# A BVH cut to its first $seed_frames frames, still valid.
cut_bvh() {
    awk -v n="$seed_frames" '
        BEGIN { motion = 0; left = -1 }
        { sub(/\r$/, "") }
        motion == 0 { print; if ($1 == "MOTION") motion = 1; next }
        /^[ \t]*Frames:/ { f = $2 + 0; if (f > n) f = n; print "Frames: " f; left = f; next }
        /^[ \t]*Frame Time:/ { print; next }
        left > 0 { print; left-- }
    ' "$1"
}
# An AMC cut after frame $seed_frames.
cut_amc() {
    awk -v n="$seed_frames" '{ sub(/\r$/, "") } /^[0-9]+[ \t]*$/ && $1 + 0 > n { exit } { print }' "$1"
}

for f in "$corpus"/*/*.bvh assets/*.bvh; do
    [[ -f $f ]] || continue
    name=$(basename "$(dirname "$f")")_$(basename "$f")
    cut_bvh "$f" > "$seeds/bvh/$name"
    cp "$seeds/bvh/$name" "$seeds/track/$name"
done
for f in "$corpus"/*/*.asf; do [[ -f $f ]] && cp "$f" "$seeds/asf/"; done
for f in "$corpus"/*/*.amc; do [[ -f $f ]] && cut_amc "$f" > "$seeds/amc/$(basename "$f")"; done
for f in "$corpus"/*/*.gltf "$corpus"/*/*.glb; do [[ -f $f ]] && cp "$f" "$seeds/gltf/"; done
for f in "$corpus"/*/*.c3d; do [[ -f $f ]] && cp "$f" "$seeds/c3d/"; done
printf 'PathFileType\t4\t(X/Y/Z)\tseed.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n60\t60\t3\t2\tmm\t60\t1\t3\nFrame#\tTime\tLFHD\t\t\tRFHD\t\t\nX1\tY1\tZ1\tX2\tY2\tZ2\n\n1\t0\t10\t1600\t20\t-10\t1600\t20\n2\t0.0166667\t11\t1601\t21\t\t\t\n3\t0.0333333\tNaN\tNaN\tNaN\t-12\t1602\t22\n' \
    | sed 's/^X1/\t\tX1/' > "$seeds/trc/seed.trc"
asf=$(ls "$corpus"/*/05.asf 2>/dev/null | head -n1 || true)
export PUPPETRY_FUZZ_ASF=${asf:-}

cargo +nightly fuzz build --sanitizer none --debug-assertions >/dev/null 2>fuzz/logs/build.log \
    || { tail -n 20 fuzz/logs/build.log >&2; echo "error: cargo fuzz build failed (fuzz/logs/build.log)" >&2; exit 2; }

printf '%-7s %12s %9s %12s %8s\n' target executions exec/s "1M takes" crashes
status=0
for t in "${targets[@]}"; do
    mkdir -p "fuzz/corpus/$t" "fuzz/artifacts/$t"
    stamp=fuzz/logs/$t.start
    touch "$stamp"
    # Inputs up to 64 KiB (the seeds are cut to fit); the tracking path gets 30 s per input.
    timeout=10
    [[ $t == track ]] && timeout=30
    log=fuzz/logs/$t.log
    cargo +nightly fuzz run --sanitizer none --debug-assertions "$t" \
        "fuzz/corpus/$t" "$seeds/$t" -- \
        -max_total_time="$seconds" -max_len=65536 -timeout="$timeout" -rss_limit_mb=4096 \
        -print_final_stats=1 -fork=0 >"$log" 2>&1 || true
    execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n1)
    execs=${execs:-0}
    rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -n1)
    rate=${rate:-0}
    found=$(find "fuzz/artifacts/$t" -type f -newer "$stamp")
    crashes=$(printf '%s' "$found" | grep -c . || true)
    if [[ $rate -gt 0 ]]; then
        million=$(awk -v r="$rate" 'BEGIN { s = 1e6 / r; if (s < 3600) printf "%.0f min", s / 60; else printf "%.1f h", s / 3600 }')
    else
        million="-"
    fi
    printf '%-7s %12s %9s %12s %8s\n' "$t" "$execs" "$rate" "$million" "$crashes"
    if [[ $crashes -gt 0 ]]; then
        status=1
        printf '%s\n' "$found" | sed 's/^/  /'
        grep -m1 -A3 "panicked" "$log" | sed 's/^/  /' || true
    fi
done
exit $status
