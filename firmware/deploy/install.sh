#!/bin/sh
# Installs rigd on the rig's Raspberry Pi (docs/deploy.md). Idempotent: run it again after a
# rebuild or a change here; files are replaced only when they differ, the user and groups
# made only when missing, an existing /etc/rigd/rigd.toml is kept (the new example goes
# beside it as rigd.toml.example).
#
#   sudo firmware/deploy/install.sh [--rigd PATH] [--prefix /usr/local] [--no-network]
#                                   [--host-link] [--no-start] [--dry-run]
#
#   --rigd PATH    the rigd binary (default: build/firmware/rigd, or build-arm64/...)
#   --no-network   do not install the systemd-networkd files (the NIC is set up otherwise)
#   --host-link    the mapper runs on another machine (docs/host.md): LCM's multicast route on
#                  the host-facing NIC (30-rig-host.network) instead of lo (20-rig-lcm.network),
#                  and ttl=1 in a new /etc/rigd/rigd.toml (an existing one is only checked)
#   --no-start     install and enable, but do not (re)start rigd
#   --dry-run      print what would change, change nothing
set -eu

here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
prefix=/usr/local
rigd=""
network=1
host_link=0
start=1
dry=0
while [ $# -gt 0 ]; do
    case "$1" in
        --rigd) rigd=$2; shift 2 ;;
        --prefix) prefix=$2; shift 2 ;;
        --no-network) network=0; shift ;;
        --host-link) host_link=1; shift ;;
        --no-start) start=0; shift ;;
        --dry-run) dry=1; shift ;;
        -h|--help) sed -n '2,16p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
        *) echo "install.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
    esac
done
if [ -z "$rigd" ]; then
    for c in "$root/build-arm64/firmware/rigd" "$root/build/firmware/rigd"; do
        if [ -x "$c" ]; then rigd=$c; break; fi
    done
fi
[ -n "$rigd" ] && [ -x "$rigd" ] || { echo "install.sh: no rigd binary (build it, or --rigd PATH)" >&2; exit 1; }
if [ "$dry" = 0 ] && [ "$(id -u)" != 0 ]; then
    echo "install.sh: run as root (sudo), or --dry-run" >&2
    exit 1
fi

changed=0
run() {
    if [ "$dry" = 1 ]; then echo "would: $*"; else "$@"; fi
}
# put SRC DEST MODE: copy when missing or different; say so.
put() {
    if [ -f "$2" ] && cmp -s "$1" "$2"; then return 0; fi
    echo "install: $2"
    run install -D -m "$3" "$1" "$2"
    changed=1
}

# 1. The binary and the docs.
put "$rigd" "$prefix/bin/rigd" 0755
[ -f "$root/docs/deploy.md" ] && put "$root/docs/deploy.md" "$prefix/share/doc/rigd/deploy.md" 0644
[ -f "$root/docs/rigd.md" ] && put "$root/docs/rigd.md" "$prefix/share/doc/rigd/rigd.md" 0644

# 2. The user: systemd-sysusers when there is one, else useradd.
put "$here/rigd.sysusers.conf" /usr/lib/sysusers.d/rigd.conf 0644
if ! id rig >/dev/null 2>&1; then
    if command -v systemd-sysusers >/dev/null 2>&1; then
        run systemd-sysusers /usr/lib/sysusers.d/rigd.conf
    else
        run useradd --system --home-dir /var/lib/rigd --shell /usr/sbin/nologin --user-group rig
        run usermod -a -G dialout rig
    fi
fi
if id rig >/dev/null 2>&1 && ! id -nG rig | tr ' ' '\n' | grep -qx dialout; then
    run usermod -a -G dialout rig
fi

# 3. The configuration: keep the user's, offer the new example beside it. With --host-link
#    the example publishes with ttl=1 (docs/host.md "The rig's side").
toml="$here/rigd.toml"
if [ "$host_link" = 1 ]; then
    toml=$(mktemp)
    trap 'rm -f "$toml"' EXIT
    sed 's|^url = "udpm://239.255.76.67:7667?ttl=0"|url = "udpm://239.255.76.67:7667?ttl=1"|' \
        "$here/rigd.toml" > "$toml"
fi
if [ -f /etc/rigd/rigd.toml ]; then
    put "$toml" /etc/rigd/rigd.toml.example 0644
    if [ "$host_link" = 1 ] && grep -q '^url *= *".*ttl=0' /etc/rigd/rigd.toml; then
        echo "install: /etc/rigd/rigd.toml publishes with ttl=0 (this machine only): set" \
             "[lcm] url = \"udpm://239.255.76.67:7667?ttl=1\" for the host (docs/host.md)" >&2
    fi
else
    put "$toml" /etc/rigd/rigd.toml 0644
fi
if [ "$dry" = 0 ]; then
    "$prefix/bin/rigd" --check-config /etc/rigd/rigd.toml
fi

# 4. udev names and latency timer; sysctl receive buffers; the lidar NIC.
udev_before=$changed
put "$here/99-rig-serial.rules" /etc/udev/rules.d/99-rig-serial.rules 0644
if [ "$changed" != "$udev_before" ]; then
    run udevadm control --reload-rules
    run udevadm trigger --subsystem-match=tty --subsystem-match=usb-serial --action=add
fi
sysctl_before=$changed
put "$here/60-rigd.conf" /etc/sysctl.d/60-rigd.conf 0644
[ "$changed" != "$sysctl_before" ] && run sysctl -p /etc/sysctl.d/60-rigd.conf
# One multicast route for LCM: on lo (this machine) or on the host-facing NIC (--host-link).
# The other file is removed when it is ours unchanged, else left with a warning.
unput() {
    [ -f "$2" ] || return 0
    if cmp -s "$1" "$2"; then
        echo "remove: $2"
        run rm -f "$2"
        changed=1
    else
        echo "install: $2 differs from $1: left in place; two 224.0.0.0/4 routes clash" >&2
    fi
}
if [ "$network" = 1 ]; then
    net_before=$changed
    put "$here/10-rig-lidar.network" /etc/systemd/network/10-rig-lidar.network 0644
    if [ "$host_link" = 1 ]; then
        unput "$here/20-rig-lcm.network" /etc/systemd/network/20-rig-lcm.network
        put "$here/30-rig-host.network" /etc/systemd/network/30-rig-host.network 0644
    else
        unput "$here/30-rig-host.network" /etc/systemd/network/30-rig-host.network
        put "$here/20-rig-lcm.network" /etc/systemd/network/20-rig-lcm.network 0644
    fi
    if [ "$changed" != "$net_before" ]; then
        run systemctl enable systemd-networkd
        run networkctl reload
    fi
fi

# 5. The unit.
unit_before=$changed
put "$here/rigd.service" /etc/systemd/system/rigd.service 0644
[ "$changed" != "$unit_before" ] && run systemctl daemon-reload
run systemctl enable rigd.service
if [ "$start" = 1 ]; then
    if [ "$changed" = 1 ] || ! systemctl is-active --quiet rigd.service; then
        run systemctl restart rigd.service
    fi
fi
[ "$changed" = 0 ] && echo "install: nothing changed"
echo "check: systemctl status rigd; journalctl -u rigd -f; tools/bench --real /etc/rigd/rigd.toml --out /tmp/rig-check"
