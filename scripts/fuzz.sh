#!/usr/bin/env bash
# Fuzzes every reader for SECONDS each (default 60): OBJ, STL, PLY, face
# list, scene TOML, scene building, GarmentCode, SVG and DXF patterns.
# See docs/fuzzing.md.
#
#   scripts/fuzz.sh [SECONDS_PER_TARGET]
#
# Engine: libFuzzer (coverage guided) when cargo-fuzz is installed
# (`cargo install cargo-fuzz`), on the stable toolchain through
# RUSTC_BOOTSTRAP=1; otherwise the seeded mutation engine of fuzz/, which
# needs nothing but cargo. Environment:
#   MUSLIN_FUZZ_ENGINE=libfuzzer|stable   force an engine (default: auto)
#   MUSLIN_FUZZ_TARGETS="obj ply"         a subset of the targets
#   MUSLIN_FUZZ_SANITIZER=address         libFuzzer with ASan (default none)
# Seeds are written to fuzz/corpus/<target>/ from shared/assets each run;
# failing inputs land in fuzz/artifacts/<target>/ and the exit code is 1.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
engine=${MUSLIN_FUZZ_ENGINE:-auto}
sanitizer=${MUSLIN_FUZZ_SANITIZER:-none}

cargo build --release -q -p muslin-fuzz
bin=target/release/muslin-fuzz
targets=${MUSLIN_FUZZ_TARGETS:-$("$bin" list | tr '\n' ' ')}
"$bin" seeds fuzz/corpus >/dev/null

if [ "$engine" = auto ]; then
    if cargo fuzz --version >/dev/null 2>&1; then engine=libfuzzer; else engine=stable; fi
fi
echo "== fuzzing with $engine, ${seconds} s per target: $targets"
mkdir -p fuzz/logs
failed=()
for t in $targets; do
    log=fuzz/logs/$t.log
    case $engine in
        libfuzzer)
            if RUSTC_BOOTSTRAP=1 cargo fuzz run "$t" --features libfuzzer -s "$sanitizer" \
                -- -max_total_time="$seconds" -timeout=10 -rss_limit_mb=4096 \
                -max_len=131072 -print_final_stats=1 >"$log" 2>&1; then
                runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo '?')
                cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 || true)
                echo "$t: $runs inputs, $cov, no failure (log: $log)"
            else
                echo "$t: FAILED, see $log and fuzz/artifacts/$t/"
                grep -E 'panicked|ERROR|SUMMARY|Test unit written' "$log" | head -5 || true
                failed+=("$t")
            fi
            ;;
        stable)
            if "$bin" run "$t" --seconds "$seconds" 2>&1 | tee "$log"; then :; else failed+=("$t"); fi
            ;;
        *)
            echo "unknown MUSLIN_FUZZ_ENGINE '$engine' (libfuzzer or stable)" >&2
            exit 2
            ;;
    esac
done
if [ ${#failed[@]} -gt 0 ]; then
    echo "== failures in: ${failed[*]}"
    exit 1
fi
echo "== no failures"
