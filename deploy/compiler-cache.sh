# Sourced by deploy/build.sh and tests/sanitizers/build.sh: sets `compiler_cache`, the CMake
# options that compile through ccache when it is installed (deploy/install-deps.sh installs it).
# The cache lives outside the checkout (ccache's default, ~/.cache/ccache, or $CCACHE_DIR), and
# paths are hashed relative to the checkout (CCACHE_BASEDIR), so a fresh clone of the same sources
# elsewhere (a CI run) reuses what an earlier build compiled. The sloppiness lets ccache cache the
# test programs that use precompiled headers (tests/CMakeLists.txt).
compiler_cache=()
if command -v ccache > /dev/null 2>&1 && [ "${STSCULPT_CCACHE:-1}" != 0 ]; then
  export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$root}"
  export CCACHE_SLOPPINESS="${CCACHE_SLOPPINESS:-pch_defines,time_macros,include_file_mtime,include_file_ctime}"
  compiler_cache=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
