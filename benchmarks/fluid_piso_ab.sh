#!/usr/bin/env bash
# Interleaved A/B timing of two checkouts on the PISO-step benchmark (benchmarks/fluid_piso_step.py,
# 50k hexahedra): PAIRS pairs base new base new ..., each run from its own tree.
#   BASE=/tmp/piso-base bash benchmarks/fluid_piso_ab.sh [OUT] ; PAIRS=4 STEPS=10
# BASE is the baseline checkout (e.g. `git worktree add /tmp/piso-base <commit>`); the other is this one.
# Prints each run's median step (ms) and the 1-min load, then the per-pair ratios new/base and their median.
set -euo pipefail
HERE="$(cd "$(dirname "$0")/.." && pwd)"
BASE="${BASE:?set BASE to the baseline checkout}"
OUT="${1:-/tmp/piso_ab}"
PAIRS="${PAIRS:-4}"; STEPS="${STEPS:-10}"
mkdir -p "$OUT"
printf 'pair\tcode\tmedian_ms\tload\n' > "$OUT/results.tsv"
for k in $(seq 1 "$PAIRS"); do
    for code in base new; do
        tree="$HERE"; [ "$code" = base ] && tree="$BASE"
        load=$(cut -d' ' -f1 /proc/loadavg)
        (cd "$tree" && PYTHONPATH="$tree" python benchmarks/fluid_piso_step.py --steps "$STEPS") > "$OUT/log.${code}_$k"
        ms=$(sed -n 's/^PISO step: median wall \([0-9.]*\) ms.*/\1/p' "$OUT/log.${code}_$k")
        printf '%s\t%s\t%s\t%s\n' "$k" "$code" "$ms" "$load" | tee -a "$OUT/results.tsv"
    done
done
python3 - "$OUT/results.tsv" <<'PY'
import csv, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1]), delimiter="\t"))
ms = {(r["pair"], r["code"]): float(r["median_ms"]) for r in rows}
pairs = sorted({r["pair"] for r in rows})
ratios = [ms[(p, "new")] / ms[(p, "base")] for p in pairs]
for code in ("base", "new"):
    vals = [ms[(p, code)] for p in pairs]
    print(f"{code}: median of medians {statistics.median(vals):.1f} ms (runs {' '.join(f'{v:.1f}' for v in vals)})")
print("ratios new/base:", " ".join(f"{x:.3f}" for x in ratios), f"median {statistics.median(ratios):.3f}")
PY
