#!/bin/sh
# Makes what the TLS router and its clients need.
#
# Usage: nodes/zenoh/make-certs.sh [--force] [DIR] [HOST...]     (needs openssl)
#
# DIR (default certs) gets what the nodes use, and may sit on a cluster's shared
# filesystem (`gran-node submit --tls DIR`):
#   ca.pem              the certificate authority's certificate (every node)
#   router.pem/.key     the router's certificate, valid for every HOST given (names or
#                       addresses the clients connect to; localhost and 127.0.0.1 are
#                       always included), and its key (the router's host only)
#   users.txt           user:password lines for the router, random passwords (router only)
#   router-tls.json5, engine-tls.json5, analyzer-tls.json5, recorder-tls.json5
#                       the configs of nodes/zenoh/ with those passwords and the absolute
#                       paths of DIR filled in: pass each to its node's --config
# DIR-ca/ca.key, beside DIR and never inside it, is the authority's private key: keep
# it off the cluster (it signs certificates every node trusts). A rerun refuses an
# existing DIR or DIR-ca unless --force, which replaces both (new authority, new
# passwords). Everything is written with umask 077 (readable by you only); openssl's
# own errors are shown, and any failure exits non-zero.
set -eu
umask 077
here=$(cd "$(dirname "$0")" && pwd)
force=no
if [ "${1:-}" = "--force" ]; then force=yes; shift; fi
dir=${1:-certs}
[ $# -gt 0 ] && shift
fail() { echo "make-certs.sh: $*" >&2; exit 2; }
command -v openssl >/dev/null 2>&1 || fail "openssl is not on PATH"
case "$dir" in -*) fail "unknown option $dir (usage: make-certs.sh [--force] [DIR] [HOST...])" ;; esac
san="DNS:localhost,IP:127.0.0.1"
for h in "$@"; do
  case "$h" in
    *[!0-9A-Fa-f:.]*:*|*:*[!0-9A-Fa-f:.]*) fail "host '$h' is neither a name nor an address" ;;
    *:*) san="$san,IP:$h" ;;
    ""|-*|.*|*..*|*[!A-Za-z0-9.-]*) fail "host '$h' is not a host name (letters, digits, '-' and '.') or an address" ;;
    *[!0-9.]*) san="$san,DNS:$h" ;;
    *) san="$san,IP:$h" ;;
  esac
done
dir=${dir%/}
parent=$(cd "$(dirname "$dir")" 2>/dev/null && pwd) || fail "no folder $(dirname "$dir")"
name=$(basename "$dir")
dir="$parent/$name"
ca_dir="$parent/$name-ca"
for d in "$dir" "$ca_dir"; do
  if [ -e "$d" ] && [ "$force" = no ] && [ -n "$(ls -A "$d" 2>/dev/null || echo x)" ]; then
    fail "$d exists: refusing to replace its authority and passwords (--force to replace)"
  fi
done
# Everything is made in a scratch folder and moved into place only when whole.
work=$(mktemp -d "$parent/.$name.XXXXXX")
trap 'rm -rf "$work"' EXIT
mkdir "$work/certs" "$work/ca"
w="$work/certs"
# openssl's own messages are shown when it fails, and only then.
ossl() { openssl "$@" 2>"$work/err" || { cat "$work/err" >&2; exit 1; }; }
ec="-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes"
ossl req -x509 $ec -days 825 -subj "/CN=gran-node CA" \
  -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign" \
  -keyout "$work/ca/ca.key" -out "$w/ca.pem"
ossl req $ec -subj "/CN=gran-node router" -keyout "$w/router.key" -out "$work/router.csr"
printf 'subjectAltName=%s\nbasicConstraints=critical,CA:FALSE\nkeyUsage=critical,digitalSignature\nextendedKeyUsage=serverAuth\n' \
  "$san" > "$work/router.ext"
ossl x509 -req -days 825 -in "$work/router.csr" -CA "$w/ca.pem" -CAkey "$work/ca/ca.key" \
  -CAcreateserial -CAserial "$work/ca/ca.srl" -extfile "$work/router.ext" -out "$w/router.pem"
chmod 600 "$work/ca/ca.key" "$w/router.key"
: > "$w/users.txt"
for role in router engine analyzer recorder; do
  pw=$(openssl rand -hex 16)
  [ "$role" = router ] || printf '%s:%s\n' "$role" "$pw" >> "$w/users.txt"
  sed -e "s|$role-secret-change-me|$pw|" -e "s|\"certs/|\"$dir/|g" \
    "$here/$role-tls.json5" > "$w/$role-tls.json5"
done
chmod 600 "$w/users.txt" "$w"/*-tls.json5
rm -rf "$dir" "$ca_dir"
mv "$w" "$dir"
mv "$work/ca" "$ca_dir"
echo "made $dir/ca.pem and $dir/router.pem (for $san)"
echo "the authority's key: $ca_dir/ca.key (keep it off the cluster)"
echo "random passwords: $dir/users.txt (the router's logins, mode 600)"
echo "configs with them: $dir/router-tls.json5 (router), $dir/engine-tls.json5,"
echo "  $dir/analyzer-tls.json5, $dir/recorder-tls.json5 (clients: copy each, with"
echo "  ca.pem, to its host, and set its connect endpoint to the router's host)"
