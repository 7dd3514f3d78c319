#!/usr/bin/env bash
# edmd3d.sh - time Smallenburg's 3D hard-sphere EDMD (github.com/FSmallenburg/EDMD)
# as shipped, at a chosen N / packing fraction / run time, and report CPU time
# per collision.  Optionally does the same for gran-node's 3D MD (--gran BIN).
#
# The EDMD checkout is never modified: it is copied to a temp dir, and in the
# copy exactly these lines of <Variant>/md<Variant>.c are rewritten with sed:
#   double maxtime = ...;       -> run time (simulation time units, tau)
#   int initialconfig = 0;      -> 1 (FCC start; the repo ships no init.sph)
#   double packfrac = ...;      -> phi
#   int N = ...;                -> N (the FCC start needs N = 4*k^3)
#   const int usethermostat = ...;  (only with --thermostat on|off)
# It is then built with its own Makefile (gcc -Wall -Ofast -funroll-loops
# -march=native), run, and the collision count is read from the last
# "Collisions: N" line the program prints (one count per pair collision).
#
# Output (stdout), one line per run:
#   edmd VARIANT N=.. phi=.. collisions=.. cpu_s=.. us_per_collision=..
# Diagnostics (compile command, cell grid, thermostat) go to stderr.
#
# Examples:
#   bench/edmd3d.sh --edmd /tmp/edmd --n 16384 --phi 0.0393 --time 1400
#   bench/edmd3d.sh --edmd /tmp/edmd --variant Single --thermostat off \
#       --n 62500 --phi 0.0098 --time 100 --repeat 3
set -euo pipefail

prog=${0##*/}

usage() {
    cat <<EOF
usage: $prog [--edmd DIR [--variant Cell|Single] [--thermostat shipped|on|off]]
             [--gran BIN] --n N --phi PHI --time T [--repeat K] [--keep]

  --edmd DIR     EDMD checkout (top level, containing Cell/ and Single/)
  --variant V    Cell (default) or Single
  --thermostat   shipped (default: leave the source alone; Cell ships it off,
                 Single ships it ON), on, or off
  --gran BIN     also run gran-node's 3D MD (BIN bench --scene, same N and phi),
                 alternating with EDMD run by run
  --gran-tau T   gran-node's run length in collisions per sphere (default 100)
  --n N          number of spheres; EDMD's FCC start needs N = 4*k^3
                 (e.g. 4000, 16384, 62500)
  --phi PHI      packing fraction
  --time T       simulated time (units of tau); choose T for a 20-60 s run
  --repeat K     run K times (default 1), one output line per run
  --keep         keep the temp dir (its path is printed on stderr)
EOF
}

die() { echo "$prog: error: $*" >&2; exit 1; }
note() { echo "$prog: $*" >&2; }

edmd_dir="" variant="Cell" thermostat="shipped" gran_bin="" gran_tau=100
edmd_built="" thermo_state=""
n="" phi="" runtime="" repeat=1 keep=0

while [ $# -gt 0 ]; do
    case $1 in
        --edmd) edmd_dir=${2:?--edmd needs a directory}; shift 2 ;;
        --variant) variant=${2:?--variant needs Cell or Single}; shift 2 ;;
        --thermostat) thermostat=${2:?--thermostat needs shipped, on or off}; shift 2 ;;
        --gran) gran_bin=${2:?--gran needs a binary}; shift 2 ;;
        --gran-tau) gran_tau=${2:?--gran-tau needs a number}; shift 2 ;;
        --n) n=${2:?--n needs a number}; shift 2 ;;
        --phi) phi=${2:?--phi needs a number}; shift 2 ;;
        --time) runtime=${2:?--time needs a number}; shift 2 ;;
        --repeat) repeat=${2:?--repeat needs a number}; shift 2 ;;
        --keep) keep=1; shift ;;
        -h|--help) usage; exit 0 ;;
        *) usage >&2; die "unknown argument: $1" ;;
    esac
done

[ -n "$edmd_dir" ] || [ -n "$gran_bin" ] || { usage >&2; die "give --edmd DIR and/or --gran BIN"; }
[[ $n =~ ^[0-9]+$ ]] || die "--n must be a positive integer (got '$n')"
[[ $phi =~ ^[0-9]*\.?[0-9]+([eE][-+]?[0-9]+)?$ ]] || die "--phi must be a number (got '$phi')"
[[ $runtime =~ ^[0-9]*\.?[0-9]+([eE][-+]?[0-9]+)?$ ]] || die "--time must be a number (got '$runtime')"
[[ $repeat =~ ^[1-9][0-9]*$ ]] || die "--repeat must be a positive integer (got '$repeat')"
case $variant in Cell|Single) ;; *) die "--variant must be Cell or Single (got '$variant')" ;; esac
case $thermostat in shipped|on|off) ;; *) die "--thermostat must be shipped, on or off (got '$thermostat')" ;; esac

# timed_run OUT CMD...: run CMD with stdout to OUT and write its user+system
# CPU seconds to $work/cpu_s (a file, so it also works from a subshell).
timed_run() {
    local out=$1; shift
    local tfile
    tfile=$(mktemp)
    if [ -x /usr/bin/time ]; then
        if ! /usr/bin/time -f "%U %S" -o "$tfile" "$@" >"$out"; then
            rm -f "$tfile"; return 1
        fi
    else
        local TIMEFORMAT='%U %S'
        if ! { time "$@" >"$out" 2>"$out.stderr"; } 2>"$tfile"; then
            rm -f "$tfile"; return 1
        fi
    fi
    awk 'NF>=2 { u=$(NF-1); s=$NF } END { printf "%.3f\n", u+s }' "$tfile" >"$work/cpu_s"
    rm -f "$tfile"
}

# edit_line FILE WHAT REGEX REPLACEMENT: the basic regex REGEX must match
# exactly one line of FILE; sed 's|REGEX|REPLACEMENT|' is applied to it.
edit_line() {
    local file=$1 what=$2 re=$3 rep=$4 count
    count=$(grep -c -- "$re" "$file" || true)
    [ "$count" = 1 ] || die "in $edmd_dir/$variant/${file##*/} (edited copy: $file): the line that sets $what (pattern '$re') matched $count lines, expected exactly 1 - has the EDMD source changed?"
    sed -i "s|$re|$rep|" "$file"
}

work=""
cleanup() {
    if [ -n "$work" ] && [ -d "$work" ]; then
        if [ "$keep" = 1 ]; then note "kept temp dir $work"; else rm -rf "$work"; fi
    fi
}
trap cleanup EXIT

run_edmd() {
    [ -d "$edmd_dir/$variant" ] || die "no $variant/ directory in EDMD checkout '$edmd_dir'"
    local k=1
    while [ $((4 * k * k * k)) -lt "$n" ]; do k=$((k + 1)); done
    [ $((4 * k * k * k)) -eq "$n" ] || die "EDMD's FCC start needs N = 4*k^3 (e.g. $((4 * k * k * k))); got N=$n"

    work=$(mktemp -d "${TMPDIR:-/tmp}/edmd3d.XXXXXX")
    # copy the checkout (without any .git) so the original stays untouched
    (cd "$edmd_dir" && tar --exclude=.git -cf - .) | (cd "$work" && tar -xf -)
    local dir="$work/$variant" src="$work/$variant/md$variant.c"
    [ -f "$src" ] || die "source file not found: $src"

    # maxtime: 'double maxtime = 10;  //Simulation stops at this time'
    edit_line "$src" "the run time (maxtime)" \
        '^\(double maxtime = \)[-+0-9.eE]*;' "\1$runtime;"
    # initialconfig: '= 0 load from file, 1 = FCC crystal'
    edit_line "$src" "the initial configuration (initialconfig)" \
        '^\(int initialconfig = \)[0-9]*;' '\11;'
    # packfrac: 'Packing fraction (for initialconfig = 1)'
    edit_line "$src" "the packing fraction (packfrac)" \
        '^\(double packfrac = \)[-+0-9.eE]*;' "\1$phi;"
    # N: 'Number of particles (for FCC)'
    edit_line "$src" "the number of particles (N)" \
        '^\(int N = \)[0-9]*;' "\1$n;"
    case $thermostat in
        on) edit_line "$src" "the thermostat switch (usethermostat)" \
                '^\(const int usethermostat = \)[0-9]*;' '\11;' ;;
        off) edit_line "$src" "the thermostat switch (usethermostat)" \
                '^\(const int usethermostat = \)[0-9]*;' '\10;' ;;
    esac
    local thermo
    thermo=$(grep -m1 -o '^const int usethermostat = [0-9]*' "$src" | awk '{print $NF}')

    [ -f "$dir/Makefile" ] || die "no shipped Makefile: $dir/Makefile"
    rm -f "$dir/md"
    local buildlog="$work/build.log"
    if ! make -C "$dir" >"$buildlog" 2>&1; then
        cat "$buildlog" >&2; die "build failed in $dir (shipped Makefile)"
    fi
    note "built: $(grep -m1 -E '^(gcc|cc|g\+\+|clang)' "$buildlog" || echo 'make (see Makefile)')"
    [ -x "$dir/md" ] || die "build produced no $dir/md"

    edmd_built="$dir"
    thermo_state="$thermo"
}

# run_edmd_once I: one timed run of the built copy.
run_edmd_once() {
    local i=$1 dir=$edmd_built thermo=$thermo_state out coll simt cells cpu_s
    {
        out="$work/run$i.out"
        (cd "$dir" && timed_run "$out" ./md) || { tail -n 20 "$out" >&2; die "EDMD run failed (see output above)"; }
        cpu_s=$(cat "$work/cpu_s")
        grep -q '^Total time simulated' "$out" || { tail -n 20 "$out" >&2; die "EDMD did not finish normally"; }
        coll=$(grep -o 'Collisions: [0-9]*' "$out" | tail -n 1 | awk '{print $2}')
        simt=$(grep -o '^Simtime: [0-9.]*' "$out" | tail -n 1 | awk '{print $2}')
        if [ -z "$coll" ] || [ "$coll" -eq 0 ]; then
            die "no collisions counted in EDMD output ($out)"
        fi
        cells=$(grep -E '^(Cells|Maximum cellsize)' "$out" | tr '\n' ' ')
        note "edmd $variant run $i: last report at t=$simt, usethermostat=$thermo, $cells"
        echo "edmd $variant N=$n phi=$phi collisions=$coll cpu_s=$cpu_s us_per_collision=$(awk -v c="$cpu_s" -v k="$coll" 'BEGIN { printf "%.3f", 1e6 * c / k }')"
    }
}

# gran-node's side: a scene file with the same N and phi (n = 6 phi / pi, cube side
# (N/n)^(1/3), as EDMD's box), elastic, no warm-up, run for --gran-tau collisions per
# sphere by `BIN bench --scene FILE`, which prints "... K collisions (tau T) ...".
run_gran() {
    local out cpu_s coll scene density
    out="$work/gran.out" scene="$work/gran-3d.toml"
    density=$(awk -v p="$phi" 'BEGIN { printf "%.10g", 6 * p / 3.141592653589793 }')
    cat >"$scene" <<EOF
[scene]
name = "edmd3d-peer"
engine = "md"
dimension = 3
density = $density
particles = $n
restitution = 1.0
warmup_tau = 0.0
tau_max = $gran_tau
snapshot_every = $gran_tau
collision_window = $gran_tau
runs = 1
seed = 1
EOF
    if ! timed_run "$out" "$gran_bin" bench --scene "$scene"; then
        cat "$out" >&2; die "gran-node bench failed: $gran_bin"
    fi
    cpu_s=$(cat "$work/cpu_s")
    coll=$(grep -o '[0-9]* collisions (tau' "$out" | tail -n 1 | awk '{print $1}')
    if [ -z "$coll" ] || [ "$coll" -eq 0 ]; then
        cat "$out" >&2
        die "could not read the collision count from '$gran_bin bench --scene $scene'"
    fi
    note "gran: $(grep -o '[0-9]*^3 cells' "$out" | head -n 1)"
    echo "gran 3d N=$n phi=$phi collisions=$coll cpu_s=$cpu_s us_per_collision=$(awk -v c="$cpu_s" -v k="$coll" 'BEGIN { printf "%.3f", 1e6 * c / k }')"
}

# One sitting: EDMD and gran-node alternate, K times each, so that both see the same
# load on a shared machine; compare their medians as a ratio.
[ -z "$edmd_dir" ] || run_edmd
[ -n "$work" ] || work=$(mktemp -d "${TMPDIR:-/tmp}/edmd3d.XXXXXX")
for ((r = 1; r <= repeat; r++)); do
    [ -z "$edmd_dir" ] || run_edmd_once "$r"
    [ -z "$gran_bin" ] || run_gran
done
