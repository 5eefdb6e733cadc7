#!/usr/bin/env bash
# Run every fuzz target for SECONDS each (default 60): the four readers (obj, off, ply, stl)
# and the pipeline. Needs a nightly toolchain and cargo-fuzz (`cargo install cargo-fuzz`).
#
#   fuzz/run.sh 300          # five minutes per target
#   fuzz/run.sh 20 obj stl   # only these targets
#
# The seed corpus is rebuilt under fuzz/corpus/TARGET from fuzz/seeds and tests/hostile/io
# (the pipeline's inputs carry a first byte naming the reader: 0 obj, 1 off, 2 ply, 3 stl);
# what libFuzzer adds there stays between runs. A crash leaves its input under
# fuzz/artifacts/TARGET and fails the script: add it to tests/hostile/io with an expectation
# in tests/hostile_io.rs, then fix it.
set -euo pipefail
cd "$(dirname "$0")"
seconds="${1:-60}"
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(obj off ply stl pipeline)
# Memory per input: a reader allocates at most a few times the input's size, and libFuzzer's
# inputs are small (-max_len), so 2 GB means a leak or a runaway allocation.
flags=(-max_total_time="$seconds" -max_len=65536 -rss_limit_mb=2048 -timeout=20 -print_final_stats=1)

ext_of() { case "$1" in obj|off|ply|stl) echo "$1" ;; *) echo "" ;; esac; }
seed() {
  local t="$1" dir="corpus/$1" ext k=0
  mkdir -p "$dir"
  ext="$(ext_of "$t")"
  if [ -n "$ext" ]; then
    for f in seeds/*."$ext" ../tests/hostile/io/*."$ext"; do
      [ -f "$f" ] && cp "$f" "$dir/seed-$(basename "$f")"
    done
  else
    for e in obj off ply stl; do
      for f in seeds/*."$e" ../tests/hostile/io/*."$e"; do
        [ -f "$f" ] || continue
        { printf "\\$(printf '%03o' "$k")"; cat "$f"; } > "$dir/seed-$(basename "$f")"
      done
      k=$((k + 1))
    done
  fi
}

mkdir -p logs
# Its own build folder (nightly, sanitizer flags): never the main crate's.
export CARGO_TARGET_DIR="${HODGE_FUZZ_TARGET_DIR:-$PWD/target}"
start=$(date +%s)
if [ ${#targets[@]} -eq 5 ]; then
  cargo +nightly fuzz build -O
else
  for t in "${targets[@]}"; do cargo +nightly fuzz build -O "$t"; done
fi
echo "fuzz: targets built in $(( $(date +%s) - start ))s"
status=0
for t in "${targets[@]}"; do
  seed "$t"
  echo "== fuzz $t for ${seconds}s"
  rc=0
  cargo +nightly fuzz run -O "$t" "corpus/$t" -- "${flags[@]}" > "logs/$t.log" 2>&1 || rc=$?
  # The summary: libFuzzer's final stats, and on a failure the panic and the input's file.
  grep -E "^(#[0-9]+ +(DONE|INITED)|stat::number_of_executed_units|stat::peak_rss_mb|SUMMARY|thread '.*' panicked|artifact_prefix|Test unit written|==[0-9]+== ERROR)" \
    "logs/$t.log" | tail -n 12 || true
  if [ "$rc" -ne 0 ]; then
    grep -A3 "panicked" "logs/$t.log" | head -n 8 || true
    echo "fuzz $t: FAILED (exit $rc; input under fuzz/artifacts/$t, log fuzz/logs/$t.log)"
    status=1
  else
    echo "fuzz $t: ok"
  fi
done
exit $status
