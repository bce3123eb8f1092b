#!/usr/bin/env bash
# Side-by-side benchmark on 5,000 sonar-like points and the same 5,000-cell grid, fixed kernel:
# the whole `bathyplan map` process (default method), `bathyplan map --exact`, and
# scikit-learn's exact GP, each as a whole process on the same cores.
# Usage: scripts/bench_map_vs_sklearn.sh   (PYTHON=... to choose the interpreter)
set -euo pipefail
cd "$(dirname "$0")/.."
PY="${PYTHON:-${BATHYPLAN_PYTHON:-.venv/bin/python}}"
cargo build --release --quiet
bin="${CARGO_TARGET_DIR:-target}/release/bathyplan"
dir="$(mktemp -d)"
[ -n "${KEEP:-}" ] || trap 'rm -rf "$dir"' EXIT; echo "work dir $dir" >&2
# 5,000 points on the paper-like site: three tracks, dense across 12 m swaths, 5 cm noise.
"$PY" - "$dir/points.csv" <<'PYEOF'
import sys, numpy as np
rng = np.random.default_rng(1)
def bed(x, y):
    dx, dy = 80.0, 40.0
    d = ((x - 10) * dy - (y - 5) * dx) / np.hypot(dx, dy)
    ridge = 4 * np.exp(-0.5 * (d / 5) ** 2)
    valley = 3 * np.exp(-0.5 * (((x - 70) / 9) ** 2 + ((y - 12) / 6) ** 2))
    return 9 + 0.02 * x + 0.01 * y - ridge + valley + 0.3 * np.sin(x / 7) * np.cos(y / 5)
n = 5000
track = rng.integers(0, 3, n)
x = rng.uniform(0, 100, n)
y = np.array([8.0, 25.0, 42.0])[track] + rng.uniform(-6, 6, n)
z = bed(x, y) + rng.normal(0, 0.05, n)
np.savetxt(sys.argv[1], np.c_[x, y, z], delimiter=",", header="x,y,depth", comments="", fmt="%.4f")
PYEOF
cat > "$dir/hyper.json" <<'JSON'
{"signal_std": 1.5, "noise_std": 0.05, "length_scales": [12.0, 6.7]}
JSON
run_map() {
  "$bin" ${BATHYPLAN_MAP_ARGS:-} map --points "$dir/points.csv" --bounds 0,0,100,50 \
    --resolution 1 --hyper "$dir/hyper.json" "$@" >/dev/null
}
t0=$(date +%s.%N)
run_map --out "$dir/map.csv"
t1=$(date +%s.%N)
run_map --exact --out "$dir/exact.csv"
te=$(date +%s.%N)
"$PY" - "$dir/points.csv" <<'PYEOF'
import sys, numpy as np
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import ConstantKernel, RBF
d = np.loadtxt(sys.argv[1], delimiter=",", skiprows=1)
X, y = d[:, :2], d[:, 2]
gx, gy = np.meshgrid(np.arange(100) + 0.5, np.arange(50) + 0.5)
Q = np.c_[gx.ravel(), gy.ravel()]
k = ConstantKernel(1.5 ** 2, "fixed") * RBF([12.0, 6.7], "fixed")
gp = GaussianProcessRegressor(k, alpha=0.05 ** 2, optimizer=None).fit(X, y - y.mean())
mu, sd = gp.predict(Q, return_std=True)
np.savetxt(sys.argv[1] + ".sk.csv", np.c_[Q, mu + y.mean(), sd ** 2], delimiter=",")
PYEOF
t2=$(date +%s.%N)
"$PY" - "$dir/map.csv" "$dir/exact.csv" "$dir/points.csv.sk.csv" <<'PYEOF'
import sys, numpy as np
b = np.loadtxt(sys.argv[3], delimiter=",")
for name, path in (("map (default)", sys.argv[1]), ("map --exact", sys.argv[2])):
    a = np.loadtxt(path, delimiter=",", skiprows=1)
    print(f"{name} vs scikit-learn: depth RMSE {np.sqrt(np.mean((a[:,2]-b[:,2])**2)):.4f} m, "
          f"variance correlation {np.corrcoef(a[:,3], b[:,3])[0,1]:.4f}, "
          f"total variance {a[:,3].sum():.4f} vs {b[:,3].sum():.4f} m^4")
PYEOF
python3 -c "import sys; a,b,e,c=map(float,sys.argv[1:]); print(f'whole process: bathyplan map {b-a:.3f} s; bathyplan map --exact {e-b:.3f} s; scikit-learn exact GP {c-e:.3f} s (exact speed-up {(c-e)/(e-b):.2f}x)')" "$t0" "$t1" "$te" "$t2"
