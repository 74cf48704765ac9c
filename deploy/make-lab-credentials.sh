#!/bin/sh
# TLS certificate + key and a tokens file for a lab's segfilld.
#
#   make-lab-credentials.sh [--dir DIR] [--host NAME]... [--ip ADDR]... [--days N]
#                           USER[:admin]...
#
# Creates in DIR (default ./segfill-credentials), keeping what exists:
#   ca.crt, ca.key          a lab certificate authority (keep ca.key offline)
#   server.crt, server.key  the daemon's certificate, signed by the CA, for
#                           every --host (DNS) and --ip, plus localhost and
#                           127.0.0.1 (for checks on the server itself)
#   tokens                  "TOKEN USER ROLE" lines, mode 0600 (segfilld --tokens)
#   users/USER.token        each user's token, to hand out (mode 0600)
# Run again with more users to add them (existing tokens stay); restart
# segfilld to load them. Clients: --ca ca.crt --token $(cat users/USER.token)
# (Python: segfill_client.connect(addr, token=..., ca="ca.crt")).
set -eu

dir=./segfill-credentials
days=825
hosts=""
ips=""
users=""
while [ $# -gt 0 ]; do
  case "$1" in
    --dir) dir=$2; shift 2 ;;
    --host) hosts="$hosts $2"; shift 2 ;;
    --ip) ips="$ips $2"; shift 2 ;;
    --days) days=$2; shift 2 ;;
    -h|--help) sed -n '2,19p' "$0"; exit 0 ;;
    -*) echo "make-lab-credentials: unknown option $1" >&2; exit 2 ;;
    *) users="$users $1"; shift ;;
  esac
done
command -v openssl >/dev/null || { echo "make-lab-credentials: needs openssl" >&2; exit 1; }
[ -n "$hosts" ] || hosts=$(hostname -f 2>/dev/null || hostname)

umask 077
mkdir -p "$dir/users"

if [ ! -f "$dir/ca.key" ]; then
  openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes \
    -keyout "$dir/ca.key" -out "$dir/ca.crt" -days "$((days + 365))" \
    -subj "/CN=segfill lab CA" \
    -addext "basicConstraints=critical,CA:TRUE" \
    -addext "keyUsage=critical,keyCertSign,cRLSign" 2>/dev/null
  echo "make-lab-credentials: CA $dir/ca.crt"
fi

if [ ! -f "$dir/server.key" ]; then
  san="DNS:localhost,IP:127.0.0.1"
  first=""
  for h in $hosts; do san="$san,DNS:$h"; [ -n "$first" ] || first=$h; done
  for i in $ips; do san="$san,IP:$i"; done
  openssl req -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes \
    -keyout "$dir/server.key" -out "$dir/server.csr" -subj "/CN=${first:-localhost}" 2>/dev/null
  printf 'basicConstraints=CA:FALSE\nkeyUsage=critical,digitalSignature,keyEncipherment\nextendedKeyUsage=serverAuth\nsubjectAltName=%s\n' \
    "$san" > "$dir/server.ext"
  openssl x509 -req -in "$dir/server.csr" -CA "$dir/ca.crt" -CAkey "$dir/ca.key" \
    -CAcreateserial -out "$dir/server.crt" -days "$days" -extfile "$dir/server.ext" 2>/dev/null
  rm -f "$dir/server.csr" "$dir/server.ext"
  echo "make-lab-credentials: server certificate $dir/server.crt for $san"
fi
openssl verify -CAfile "$dir/ca.crt" "$dir/server.crt" >/dev/null
chmod 644 "$dir/ca.crt" "$dir/server.crt"  # public; the keys stay 0600

touch "$dir/tokens"
chmod 600 "$dir/tokens"
for spec in $users; do
  user=${spec%%:*}
  role=user
  case "$spec" in *:admin) role=admin ;; *:user) ;; *:*) echo "make-lab-credentials: role of $spec must be user or admin" >&2; exit 2 ;; esac
  case "$user" in ''|*[!A-Za-z0-9._@-]*) echo "make-lab-credentials: bad user name '$user'" >&2; exit 2 ;; esac
  if awk -v u="$user" '$1 !~ /^#/ && $2 == u { found = 1 } END { exit !found }' "$dir/tokens"; then
    echo "make-lab-credentials: $user already has a token (kept)"
    continue
  fi
  token=$(openssl rand -hex 24)
  printf '%s %s %s\n' "$token" "$user" "$role" >> "$dir/tokens"
  printf '%s\n' "$token" > "$dir/users/$user.token"
  echo "make-lab-credentials: token for $user ($role) in $dir/users/$user.token"
done
