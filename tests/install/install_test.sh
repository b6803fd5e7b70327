#!/usr/bin/env bash
# The installed package on its own: installs the build into a temporary
# prefix, moves the prefix elsewhere, checks that no installed file names the
# source or build folder, then runs the default world with pictures, video and
# plots and re-renders it from the moved copy, with the source and build
# folders hidden (an empty tmpfs over each, in a private mount namespace) when
# that is allowed, and from an unrelated working folder. Last, a small CMake
# project finds the package (find_package(formation)), builds against it and
# runs a world through the installed libraries; the installed Python module,
# when built, runs a world from the moved prefix too.
#   install_test.sh SOURCE_DIR BUILD_DIR [DURATION_S]
set -euo pipefail
source_dir=$(realpath "$1")
build_dir=$(realpath "$2")
duration=${3:-40}
cmake=${CMAKE_COMMAND:-cmake}

tmp=$(mktemp -d /tmp/formation-install.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "install_test: $*" >&2; exit 1; }

"$cmake" --install "$build_dir" --prefix "$tmp/stage" >/dev/null
mv "$tmp/stage" "$tmp/moved"  # relocated after installation
prefix=$tmp/moved

for f in bin/formation lib/libformation_controllers.so lib/libformation_robots.so \
         include/formation/core/types.h include/formation/controllers/controller.h \
         include/formation/worlds/run.h \
         lib/cmake/formation/formationConfig.cmake lib/cmake/formation/formationConfigVersion.cmake \
         lib/cmake/formation/formationTargets.cmake \
         share/formation/robots/turtlebot3/urdf/turtlebot3_burger.urdf share/formation/robots/turtlebot3/LICENSE \
         share/formation/worlds/default.yaml share/formation/worlds/paper/sim1_first_order.yaml \
         share/formation/plots/plot_run.py; do
  [ -e "$prefix/$f" ] || fail "not installed: $f"
done

# No installed program or library carries a source or build path (data
# lookups, plot script, RPATH).
for dir in "$source_dir" "$build_dir"; do
  if grep -rlaF "$dir" "$prefix/bin" "$prefix/lib" --include='*' --exclude='*.cmake' 2>/dev/null | grep -q .; then
    grep -rlaF "$dir" "$prefix/bin" "$prefix/lib" --exclude='*.cmake' >&2 || true
    fail "an installed binary names $dir"
  fi
done

mkdir -p "$tmp/work"
run_installed='
set -euo pipefail
cd "$WORK"
"$PREFIX/bin/formation" run "$PREFIX/share/formation/worlds/default.yaml" --out run --render --quiet --duration "$DURATION"
for f in log.csv summary.json world.yaml snapshot_final.png snapshot_chase_final.png video.mp4 plots/formation_errors.png; do
  test -s "run/$f" || { echo "install_test: the run left no $f" >&2; exit 1; }
done
rm run/snapshot_final.png run/video.mp4
"$PREFIX/bin/formation" render run --quiet
test -s run/snapshot_final.png && test -s run/video.mp4 || { echo "install_test: render left no pictures" >&2; exit 1; }
for module in "$PREFIX"/lib/python3/dist-packages/formation*.so; do
  [ -e "$module" ] || continue
  PYTHONPATH="$PREFIX/lib/python3/dist-packages" /usr/bin/python3 -c "
import formation
assert formation.data_dir() == \"$PREFIX/share/formation\", formation.data_dir()
r = formation.run(formation.load_world(formation.data_dir() + \"/worlds/default.yaml\", duration=2))
assert len(r[\"log\"][\"t\"]) == 101
"
done
'
hidden=no
if unshare -m true 2>/dev/null; then
  hide="mount -t tmpfs none '$source_dir'"
  case "$build_dir/" in "$source_dir"/*) ;; *) hide="$hide && mount -t tmpfs none '$build_dir'" ;; esac
  if [ -d /work/shared ]; then hide="$hide && mount -t tmpfs none /work/shared"; fi
  if unshare -m sh -c "$hide && test ! -e '$source_dir/CMakeLists.txt'"; then hidden=yes; fi
fi
export WORK=$tmp/work PREFIX=$prefix DURATION=$duration
if [ $hidden = yes ]; then
  unshare -m bash -c "$hide && $run_installed"
else
  echo "install_test: no private mount namespace here; running without hiding the source" >&2
  bash -c "$run_installed"
fi
grep -q '"links"' "$tmp/work/run/summary.json" || fail "summary.json has no links"

# A project of its own against the installed package.
"$cmake" -S "$source_dir/tests/install/consumer" -B "$tmp/consumer" -DCMAKE_PREFIX_PATH="$prefix" \
         -DCMAKE_BUILD_TYPE=Release >/dev/null
"$cmake" --build "$tmp/consumer" -j2 >/dev/null
(cd "$tmp/work" && "$tmp/consumer/consumer" "$prefix/share/formation/worlds/default_kinematic.yaml" consumer_run)
test -s "$tmp/work/consumer_run/log.csv" || fail "the consumer's run left no log"
# The out-of-tree law (examples/custom_law) against the installed package,
# loaded by the installed program; rebuilding the law leaves the program as it is.
config_dir=$(dirname "$(find "$prefix" -name formationConfig.cmake | head -n 1)")
"$cmake" -DEXAMPLE="$source_dir/examples/custom_law" -DBINARY="$tmp/custom_law" -DPACKAGE="$config_dir" \
         -DFORMATION="$prefix/bin/formation" -DOUT="$tmp/work/custom_law_run" "-DTESTBED=$prefix/bin/formation" \
         -P "$source_dir/cmake/TestCustomLaw.cmake" || fail "examples/custom_law did not build or run against the installed package"
echo "install_test: installed, moved to $prefix, ran, rendered, built against and loaded a law built against it (source hidden: $hidden)"
