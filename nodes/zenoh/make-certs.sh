#!/bin/sh
# Makes what the TLS router and its clients need, in DIR (default certs):
#   ca.pem, ca.key      a certificate authority of your own (keep ca.key private)
#   router.pem/.key     the router's certificate, valid for every HOST given
#                       (names or addresses the clients connect to; localhost and
#                       127.0.0.1 are always included)
#   users.txt           user:password lines for the router, with random passwords
#   router-tls.json5, engine-tls.json5, analyzer-tls.json5, recorder-tls.json5
#                       the configs of nodes/zenoh/ with those passwords and the
#                       absolute paths of DIR filled in: pass them to --config
# Everything is written with umask 077 (readable by you only).
# Usage: nodes/zenoh/make-certs.sh [DIR] [HOST...]     (needs openssl)
set -eu
umask 077
here=$(cd "$(dirname "$0")" && pwd)
dir=${1:-certs}
[ $# -gt 0 ] && shift
mkdir -p "$dir"
dir=$(cd "$dir" && pwd)
san="DNS:localhost,IP:127.0.0.1"
for h in "$@"; do
  case "$h" in
    *:*) san="$san,IP:$h" ;;
    *[!0-9.]*) san="$san,DNS:$h" ;;
    *) san="$san,IP:$h" ;;
  esac
done
ec="-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes"
openssl req -x509 $ec -days 825 -subj "/CN=gran-node CA" \
  -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign" \
  -keyout "$dir/ca.key" -out "$dir/ca.pem" 2>/dev/null
openssl req $ec -subj "/CN=gran-node router" \
  -keyout "$dir/router.key" -out "$dir/router.csr" 2>/dev/null
printf 'subjectAltName=%s\nbasicConstraints=critical,CA:FALSE\nkeyUsage=critical,digitalSignature\nextendedKeyUsage=serverAuth\n' \
  "$san" > "$dir/router.ext"
openssl x509 -req -days 825 -in "$dir/router.csr" -CA "$dir/ca.pem" -CAkey "$dir/ca.key" \
  -CAcreateserial -extfile "$dir/router.ext" -out "$dir/router.pem" 2>/dev/null
rm -f "$dir/router.csr" "$dir/router.ext" "$dir/ca.srl"
chmod 600 "$dir/ca.key" "$dir/router.key"
: > "$dir/users.txt"
for role in router engine analyzer recorder; do
  pw=$(openssl rand -hex 16)
  [ "$role" = router ] || printf '%s:%s\n' "$role" "$pw" >> "$dir/users.txt"
  sed -e "s|$role-secret-change-me|$pw|" -e "s|\"certs/|\"$dir/|g" \
    "$here/$role-tls.json5" > "$dir/$role-tls.json5"
done
chmod 600 "$dir/users.txt" "$dir"/*-tls.json5
echo "made $dir/ca.pem and $dir/router.pem (for $san)"
echo "random passwords: $dir/users.txt (the router's logins, mode 600)"
echo "configs with them: $dir/router-tls.json5 (router), $dir/engine-tls.json5,"
echo "  $dir/analyzer-tls.json5, $dir/recorder-tls.json5 (clients: copy each, with"
echo "  ca.pem, to its host, and set its connect endpoint to the router's host)"
