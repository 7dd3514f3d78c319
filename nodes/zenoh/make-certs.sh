#!/bin/sh
# Makes what the TLS router and its clients need, in DIR (default certs):
#   ca.pem, ca.key      a certificate authority of your own (keep ca.key private)
#   router.pem/.key     the router's certificate, valid for every HOST given
#                       (names or addresses the clients connect to; localhost and
#                       127.0.0.1 are always included)
#   users.txt           user:password lines for the router (the example passwords of
#                       nodes/zenoh/*-tls.json5: change them there and here)
# Usage: nodes/zenoh/make-certs.sh [DIR] [HOST...]     (needs openssl)
set -eu
dir=${1:-certs}
[ $# -gt 0 ] && shift
mkdir -p "$dir"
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
printf 'engine:engine-secret-change-me\nanalyzer:analyzer-secret-change-me\nrecorder:recorder-secret-change-me\n' > "$dir/users.txt"
chmod 600 "$dir/users.txt"
echo "made $dir/ca.pem, $dir/router.pem (for $san) and $dir/users.txt"
