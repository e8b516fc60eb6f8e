#!/usr/bin/env bash
# install-externals.sh — install and build the external programs yadefoam drives.
#
# What it does (each step is skipped quickly when its result is already present):
#   1. apt packages: yade, openfoam (Debian 12 ships OpenFOAM v1912 without headers), g++, bzip2,
#      python3-vtk9 (VTK for /usr/bin/python3: tests/vtk_readback.rs reads the ParaView files back),
#      openmpi-bin (mpirun for `--cfd-procs`; OpenFOAM already depends on it).
#   2. a deb-src entry for bookworm/main, derived from the existing `deb` entry
#      (/etc/apt/sources.list.d/debian.sources, deb822; fallback /etc/apt/sources.list).
#   3. `apt-get source --download-only openfoam` (the source of the installed binary version)
#      into <project>/.externals/cache/.
#   4. unpack the libraries the solver compiles against (src/OpenFOAM, src/finiteVolume,
#      src/meshTools, src/OSspecific/POSIX) and the icoFoam solver for reference into
#      <project>/.externals/openfoam-src/, and create their lnInclude/ folders.
#   5. compile openfoam_solver/porousIcoFoam with g++ into <project>/.externals/bin/porousIcoFoam,
#      only when the solver sources (or the compile command) changed (stamp file).
#   6. smoke-test the binary and Python VTK, and write <project>/.externals/env.sh for callers to
#      source.
#
# Run as root on a fresh Debian 12 machine (CI); on a machine where everything is present it
# needs no root and finishes in seconds. Environment overrides:
#   YADEFOAM_EXTERNALS_DIR  where to put the cache, sources and binaries (default <project>/.externals)
#   YADEFOAM_FORCE_REBUILD=1  rebuild the solver even if the stamp matches
set -euo pipefail
set -o errtrace

SCRIPT_DIR="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd -P)"
PROJECT_DIR="$(cd "$SCRIPT_DIR/.." && pwd -P)"
EXT_DIR="${YADEFOAM_EXTERNALS_DIR:-$PROJECT_DIR/.externals}"
CACHE_DIR="$EXT_DIR/cache"
FOAM_SRC_DIR="$EXT_DIR/openfoam-src"
BIN_DIR="$EXT_DIR/bin"
ENV_FILE="$EXT_DIR/env.sh"
SOLVER_NAME="porousIcoFoam"
SOLVER_SRC_DIR="$PROJECT_DIR/openfoam_solver/$SOLVER_NAME"
SOLVER_BIN="$BIN_DIR/$SOLVER_NAME"
SOLVER_STAMP="$BIN_DIR/$SOLVER_NAME.stamp"
FOAM_BASHRC="/usr/share/openfoam/etc/bashrc"
FOAM_PROJECT_DIR="/usr/share/openfoam"
DEBSRC_FILE="/etc/apt/sources.list.d/yadefoam-bookworm-src.sources"
DEBSRC_LIST_FILE="/etc/apt/sources.list.d/yadefoam-bookworm-src.list"
APT_PACKAGES=(yade openfoam g++ bzip2 python3-vtk9 openmpi-bin)
# Library folders (relative to the source tree root) that need lnInclude/ folders.
FOAM_LIBS=(src/OpenFOAM src/finiteVolume src/meshTools src/OSspecific/POSIX)
# Everything unpacked from the orig tarball.
FOAM_UNPACK=("${FOAM_LIBS[@]}" applications/solvers/incompressible/icoFoam)

export DEBIAN_FRONTEND=noninteractive

CURRENT_STEP="startup"
STEP_START=0
T0=$(date +%s.%N)

log() { printf 'install-externals: %s\n' "$*"; }

elapsed_since() { awk -v a="$1" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }'; }

on_error() {
    local rc=$?
    printf 'install-externals: FAILED in step "%s" (line %s, exit code %s)\n' \
        "$CURRENT_STEP" "${BASH_LINENO[0]}" "$rc" >&2
    exit "$rc"
}
trap on_error ERR

step() {
    if [ "$STEP_START" != 0 ]; then
        log "  done: $CURRENT_STEP ($(elapsed_since "$STEP_START") s)"
    fi
    CURRENT_STEP="$1"
    STEP_START=$(date +%s.%N)
    log "== $CURRENT_STEP"
}

need_root() {
    if [ "$(id -u)" != 0 ]; then
        log "step \"$CURRENT_STEP\" must modify the system ($1) and needs root; rerun as root" >&2
        return 1
    fi
}

pkg_installed() {
    dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q '^install ok installed$'
}

# ---------------------------------------------------------------------------------------------
step "apt packages (${APT_PACKAGES[*]})"
missing=()
for p in "${APT_PACKAGES[@]}"; do
    pkg_installed "$p" || missing+=("$p")
done
if [ "${#missing[@]}" = 0 ]; then
    log "all present, skipping apt-get"
else
    need_root "apt-get install ${missing[*]}"
    log "missing: ${missing[*]}; running apt-get update and apt-get install"
    apt-get update
    apt-get install -y "${missing[@]}"
fi

FOAM_SRC_VERSION="$(dpkg-query -W -f='${source:Version}' openfoam)"
log "installed openfoam source version: $FOAM_SRC_VERSION"
mkdir -p "$CACHE_DIR" "$BIN_DIR"

# ---------------------------------------------------------------------------------------------
# Any cached orig tarball of the installed upstream version (1912.200626-1 -> 1912.200626).
FOAM_UPSTREAM_VERSION="${FOAM_SRC_VERSION%-*}"
FOAM_UPSTREAM_VERSION="${FOAM_UPSTREAM_VERSION#*:}"
ORIG_TARBALL="$CACHE_DIR/openfoam_${FOAM_UPSTREAM_VERSION}.orig.tar.bz2"

# True when some deb-src entry for bookworm/main is configured.
have_debsrc_entry() {
    local f
    for f in /etc/apt/sources.list.d/*.sources; do
        [ -f "$f" ] || continue
        awk '
            function flush() { if (t ~ /(^| )deb-src( |$)/ && s ~ /(^| )bookworm( |$)/ && c ~ /(^| )main( |$)/) found = 1; t = s = c = "" }
            /^[ \t]*#/ { next }
            /^[ \t]*$/ { flush(); next }
            tolower($1) == "types:" { t = $0; sub(/^[^:]*:[ \t]*/, "", t) }
            tolower($1) == "suites:" { s = $0; sub(/^[^:]*:[ \t]*/, "", s) }
            tolower($1) == "components:" { c = $0; sub(/^[^:]*:[ \t]*/, "", c) }
            /^[Ee]nabled:[ \t]*[Nn]o/ { t = "" }
            END { flush(); exit found ? 0 : 1 }
        ' "$f" && return 0
    done
    for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list; do
        [ -f "$f" ] || continue
        grep -Eq '^[[:space:]]*deb-src[[:space:]].*[[:space:]]bookworm[[:space:]](.*[[:space:]])?main([[:space:]]|$)' "$f" && return 0
    done
    return 1
}

# Prints "URI<TAB>SIGNED-BY" of the first deb822 `deb` stanza serving bookworm/main.
deb822_bookworm_entry() {
    awk '
        function flush() {
            if (!done && t ~ /(^| )deb( |$)/ && s ~ /(^| )bookworm( |$)/ && c ~ /(^| )main( |$)/ && u != "") {
                split(u, a, /[ \t]+/); printf "%s\t%s\n", a[1], k; done = 1
            }
            t = s = c = u = k = ""
        }
        /^[ \t]*#/ { next }
        /^[ \t]*$/ { flush(); next }
        tolower($1) == "types:" { t = $0; sub(/^[^:]*:[ \t]*/, "", t) }
        tolower($1) == "suites:" { s = $0; sub(/^[^:]*:[ \t]*/, "", s) }
        tolower($1) == "components:" { c = $0; sub(/^[^:]*:[ \t]*/, "", c) }
        tolower($1) == "uris:" { u = $0; sub(/^[^:]*:[ \t]*/, "", u) }
        tolower($1) == "signed-by:" { k = $0; sub(/^[^:]*:[ \t]*/, "", k) }
        END { flush() }
    ' "$1"
}

if [ -f "$ORIG_TARBALL" ]; then
    step "deb-src entry and source download"
    log "cached: $ORIG_TARBALL, skipping"
else
    step "deb-src entry for bookworm/main"
    if have_debsrc_entry; then
        log "a deb-src entry for bookworm/main exists"
    else
        need_root "add a deb-src entry"
        entry=""
        if [ -f /etc/apt/sources.list.d/debian.sources ]; then
            entry="$(deb822_bookworm_entry /etc/apt/sources.list.d/debian.sources)"
        fi
        if [ -n "$entry" ]; then
            uri="${entry%%$'\t'*}"
            keyring="${entry#*$'\t'}"
            log "deriving from debian.sources: URI $uri, Signed-By ${keyring:-<none>}"
            {
                echo "# Added by yadefoam scripts/install-externals.sh (OpenFOAM headers come from the source package)."
                echo "Types: deb-src"
                echo "URIs: $uri"
                echo "Suites: bookworm"
                echo "Components: main"
                if [ -n "$keyring" ]; then echo "Signed-By: $keyring"; fi
            } >"$DEBSRC_FILE"
            log "wrote $DEBSRC_FILE"
        else
            # One-line format: copy the first `deb [opts] URI bookworm ... main` line as deb-src.
            line=""
            if [ -f /etc/apt/sources.list ]; then
                line="$(grep -E '^[[:space:]]*deb[[:space:]].*[[:space:]]bookworm[[:space:]](.*[[:space:]])?main([[:space:]]|$)' /etc/apt/sources.list | head -n1 || true)"
            fi
            if [ -z "$line" ]; then
                log "no deb entry for bookworm/main found in /etc/apt/sources.list.d/debian.sources or /etc/apt/sources.list" >&2
                false
            fi
            opts="$(sed -nE 's/^[[:space:]]*deb[[:space:]]+(\[[^]]*\])?.*/\1/p' <<<"$line")"
            uri="$(sed -E 's/^[[:space:]]*deb[[:space:]]+(\[[^]]*\][[:space:]]+)?([^[:space:]]+).*/\2/' <<<"$line")"
            log "deriving from /etc/apt/sources.list: URI $uri ${opts}"
            echo "deb-src ${opts:+$opts }$uri bookworm main" >"$DEBSRC_LIST_FILE"
            log "wrote $DEBSRC_LIST_FILE"
        fi
    fi

    step "apt-get source --download-only openfoam=$FOAM_SRC_VERSION"
    if ! apt-get source --print-uris "openfoam=$FOAM_SRC_VERSION" >/dev/null 2>&1; then
        log "source index not available yet: apt-get update"
        need_root "apt-get update"
        apt-get update
    fi
    # Download into a scratch folder first so that an interrupted download leaves no tarball.
    rm -rf "$CACHE_DIR/download.tmp"
    mkdir -p "$CACHE_DIR/download.tmp"
    (cd "$CACHE_DIR/download.tmp" && apt-get source --download-only "openfoam=$FOAM_SRC_VERSION")
    mv "$CACHE_DIR"/download.tmp/* "$CACHE_DIR"/
    rmdir "$CACHE_DIR/download.tmp"
    [ -f "$ORIG_TARBALL" ] || { log "expected $ORIG_TARBALL after download" >&2; false; }
    log "downloaded: $(ls "$CACHE_DIR" | tr '\n' ' ')"
fi

# ---------------------------------------------------------------------------------------------
step "unpack OpenFOAM sources and create lnInclude folders"
UNPACK_STAMP="$FOAM_SRC_DIR/.yadefoam-unpacked"
unpack_id="$(basename "$ORIG_TARBALL") ${FOAM_UNPACK[*]} lnInclude-v1"
if [ -f "$UNPACK_STAMP" ] && [ "$(cat "$UNPACK_STAMP")" = "$unpack_id" ]; then
    log "up to date: $FOAM_SRC_DIR"
else
    tmp="$FOAM_SRC_DIR.tmp"
    rm -rf "$tmp"
    mkdir -p "$tmp"
    patterns=()
    for d in "${FOAM_UNPACK[@]}"; do patterns+=("*/$d/*"); done
    log "extracting ${FOAM_UNPACK[*]} from $(basename "$ORIG_TARBALL")"
    tar -xjf "$ORIG_TARBALL" -C "$tmp" --strip-components=1 --wildcards "${patterns[@]}"
    for lib in "${FOAM_LIBS[@]}"; do
        [ -d "$tmp/$lib" ] || { log "missing $lib in the tarball" >&2; false; }
        mkdir -p "$tmp/$lib/lnInclude"
        # Relative links, so the tree stays valid if .externals moves. A name found twice gets
        # one link (the last path in sorted order).
        (cd "$tmp/$lib/lnInclude" &&
            find .. -path ../lnInclude -prune -o -type f \
                \( -name '*.H' -o -name '*.C' -o -name '*.hxx' -o -name '*.cxx' \) -print |
            LC_ALL=C sort | awk -F/ '{ last[$NF] = $0 } END { for (k in last) print last[k] }' |
            xargs -d '\n' -r ln -s -t .)
        log "  $lib/lnInclude: $(find "$tmp/$lib/lnInclude" -type l | wc -l) links"
    done
    echo "$unpack_id" >"$tmp/.yadefoam-unpacked"
    rm -rf "$FOAM_SRC_DIR"
    mv "$tmp" "$FOAM_SRC_DIR"
fi

# ---------------------------------------------------------------------------------------------
step "build $SOLVER_NAME"
[ -f "$SOLVER_SRC_DIR/$SOLVER_NAME.C" ] || { log "missing $SOLVER_SRC_DIR/$SOLVER_NAME.C" >&2; false; }
S="$FOAM_SRC_DIR/src"
CXXFLAGS=(-std=c++14 -m64 -pthread -DOPENFOAM=1912 -DWM_DP -DWM_LABEL_SIZE=32 -O2 -DNoRepository
    -ftemplate-depth-100 -fPIC -Wall -Wno-old-style-cast -Wno-unused-local-typedefs -Wno-attributes)
INCLUDES=(-I"$S/finiteVolume/lnInclude" -I"$S/meshTools/lnInclude" -I"$SOLVER_SRC_DIR"
    -I"$S/OpenFOAM/lnInclude" -I"$S/OSspecific/POSIX/lnInclude")
LDFLAGS=(-Xlinker --add-needed -Xlinker --no-as-needed -lfiniteVolume -lmeshTools -lOpenFOAM -ldl -lm)
src_hash="$(
    {
        (cd "$SOLVER_SRC_DIR" && find . -type f ! -name '*.md' -print0 | LC_ALL=C sort -z | xargs -0 sha256sum)
        echo "${CXXFLAGS[*]} ${LDFLAGS[*]} $FOAM_SRC_VERSION $(g++ -dumpfullversion)"
    } | sha256sum | cut -d' ' -f1
)"
if [ "${YADEFOAM_FORCE_REBUILD:-0}" != 1 ] && [ -x "$SOLVER_BIN" ] && [ -f "$SOLVER_STAMP" ] &&
    [ "$(cat "$SOLVER_STAMP")" = "$src_hash" ]; then
    log "up to date: $SOLVER_BIN (sources hash $src_hash)"
else
    log "compiling $SOLVER_SRC_DIR/$SOLVER_NAME.C"
    rm -f "$SOLVER_STAMP"
    g++ "${CXXFLAGS[@]}" "${INCLUDES[@]}" "$SOLVER_SRC_DIR/$SOLVER_NAME.C" -o "$SOLVER_BIN.tmp" "${LDFLAGS[@]}"
    mv "$SOLVER_BIN.tmp" "$SOLVER_BIN"
    echo "$src_hash" >"$SOLVER_STAMP"
    log "built $SOLVER_BIN"
fi

# ---------------------------------------------------------------------------------------------
step "write $ENV_FILE and smoke-test"
cat >"$ENV_FILE" <<EOF
# Generated by scripts/install-externals.sh; source it from bash (safe under set -euo pipefail).
# Puts the project's OpenFOAM solver on PATH and loads Debian's OpenFOAM v1912 environment.
export YADEFOAM_EXTERNALS_DIR="$EXT_DIR"
export YADEFOAM_POROUS_ICO_FOAM="$SOLVER_BIN"
__yadefoam_opts="\$-"
set +eu
if [ -f "$FOAM_BASHRC" ]; then
    # Debian's bashrc references helper scripts it does not ship; their errors are harmless.
    . "$FOAM_BASHRC" >/dev/null 2>&1
fi
# The OpenFOAM programs locate etc/controlDict through WM_PROJECT_DIR.
export WM_PROJECT_DIR="\${WM_PROJECT_DIR:-$FOAM_PROJECT_DIR}"
case ":\$PATH:" in
    *":$BIN_DIR:"*) ;;
    *) export PATH="$BIN_DIR:\$PATH" ;;
esac
case "\$__yadefoam_opts" in *e*) set -e ;; esac
case "\$__yadefoam_opts" in *u*) set -u ;; esac
unset __yadefoam_opts
EOF
# Check the env file under the strictest shell options, then that the solver starts.
bash -c "set -euo pipefail; . '$ENV_FILE'; command -v $SOLVER_NAME >/dev/null; command -v blockMesh >/dev/null; $SOLVER_NAME -help >/dev/null"
log "env file sources cleanly under set -euo pipefail; $SOLVER_NAME -help runs"
# Parallel solver runs (yadefoam run --cfd-procs P) need mpirun and the two mesh utilities.
for prog in mpirun decomposePar reconstructPar; do
    command -v "$prog" >/dev/null || { log "$prog is not on PATH" >&2; false; }
done
log "mpirun: $(mpirun --version 2>/dev/null | head -n 1)"
# Debian's python3-vtk9 is built for the system interpreter, not for a python3 earlier on PATH.
/usr/bin/python3 -c "import vtk" || { log "python3-vtk9 is installed but /usr/bin/python3 cannot import vtk" >&2; false; }
log "VTK $(/usr/bin/python3 -c 'import vtk; print(vtk.vtkVersion.GetVTKVersion())') imports under /usr/bin/python3"

step "summary"
log "solver binary:    $SOLVER_BIN"
log "OpenFOAM bashrc:  $FOAM_BASHRC"
log "environment file: $ENV_FILE  (source it: . $ENV_FILE)"
log "OpenFOAM sources: $FOAM_SRC_DIR"
log "total time: $(elapsed_since "$T0") s"
