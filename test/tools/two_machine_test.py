#!/usr/bin/python3
"""The rig and the host on two machines (docs/host.md): rigd and the fakes in one network
namespace, rigmap --live and lcm-logger in another, joined by a veth pair with the test's own
addresses, through tools/bench --netns --live-map, each namespace set up by docs/host.md's
marked command blocks as written.

    python3 test/tools/two_machine_test.py BUILD_DIR [--keep DIR]   (ctest -L netns)

  1. lossless: rigmap --live's trajectory.tum, scans.tum, twist.csv and map.pcd are the bytes
     of rigmap on rigd's own log (the lossless path), and the summaries' totals agree but for
     the run's timings and the events of channels the live mapper does not subscribe to; the
     link counts say nothing missing;
  2. an intruder, a third namespace on the same link (the host's side a bridge), publishes
     from before rigd starts: another rig's RIG_CALIBRATION (a real one of the run, its rig
     name changed and its MTi-30 turned by 90°) and garbage on the rig's channels (random bytes, truncated messages, lidar
     packets of the wrong size, datagrams that are not LCM). The live outputs are still the
     offline bytes, the summary counts the foreign calibrations and the undecodable messages,
     and the link counts are untouched;
  3. the same with docs/host.md's nftables rule on the host: no datagram of the intruder
     arrives (the rule's counter has them all; the summary counts nothing foreign);
  4. 2 % of the datagrams dropped on the host (tools/bench --host-drop 2): the map still
     finishes, the summary says degraded with the share nftables dropped, and the start-to-end
     error against truth.tum is at most 2x the lossless one + 5 cm.

Not root, or no network namespaces: prints why and exits 77 (CTest SKIP_RETURN_CODE).

    python3 test/tools/two_machine_test.py intrude --run RUN [--report FILE]

is the intruder (the test runs it in its namespace): it sends to LCM_GROUP:LCM_PORT from
INTRUDER_ADDR until SIGTERM, then writes what it sent by kind.
"""
import argparse
import importlib.machinery
import importlib.util
import json
import os
import random
import re
import shlex
import shutil
import signal
import socket
import struct
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
SKIP = 77
RUN_SEED, RUN_S = 21, 10  # rigsim tigs: 10.2 s of data, a static start, two saturations


def load_bench():
    """tools/bench as a module (its LCM log reader and calibration decoder)."""
    path = os.path.join(REPO, "tools", "bench")
    loader = importlib.machinery.SourceFileLoader("tumble_bench", path)
    spec = importlib.util.spec_from_loader("tumble_bench", loader)
    mod = importlib.util.module_from_spec(spec)
    loader.exec_module(mod)
    return mod


bench = load_bench()


# ---------------------------------------------------------------------------------------------
# The intruder

LCM_MAGIC = 0x4C433032  # "LC02": an LCM small message (one datagram)


def lcm_datagram(seq, channel, payload):
    return struct.pack(">II", LCM_MAGIC, seq) + channel.encode() + b"\0" + payload


def foreign_calibration(cal, name):
    """Another rig's calibration_t, made from a real one (common/lcm/calibration_t.lcm: after
    the fingerprint, mono_ns and schema, rig_name, com, com_sigma, mass, then the sensors'
    name, serial, position and orientation): another rig name and the MTi-30 turned by 90°
    (orientation 1 0 0 0 instead of the run's), so that a mapper that took it would make
    another trajectory and map."""
    at = 8 + 8 + 4
    n = struct.unpack_from(">i", cal, at)[0]
    out = cal[:at] + struct.pack(">i", len(name) + 1) + name.encode() + b"\0" + cal[at + 4 + n:]
    c = bench._Be(out, at)
    c.string()
    c.take("3d"), c.take("3d"), c.take("d")
    for _ in range(c.take("i")):
        sensor = c.string()
        c.string()
        c.take("3d")
        if sensor == "mti30":
            return out[:c.at] + struct.pack(">4d", 1.0, 0.0, 0.0, 0.0) + out[c.at + 32:]
        c.take("4d")
    raise ValueError("no mti30 in the calibration")


def wrong_size_msop(msop, size):
    """A lidar_packet_t that decodes (the fingerprint, every field) but carries `size` payload
    bytes instead of an MSOP's 1248."""
    head = bench.LIDAR_PACKET.size
    n = struct.unpack_from(">i", msop, head - 4)[0]
    return msop[:head - 4] + struct.pack(">i", size) + msop[head:head + size] + msop[head + n:]


def intrude(argv):
    ap = argparse.ArgumentParser(prog="two_machine_test.py intrude")
    ap.add_argument("--run", required=True, help="run folder: its run.lcm gives the messages")
    ap.add_argument("--report", help="write what was sent here (JSON)")
    ap.add_argument("--period", type=float, default=0.2, help="seconds between rounds")
    ap.add_argument("--name", default="intruder-rig", help="the foreign rig's name")
    ap.add_argument("--skip", action="append", default=[], metavar="KIND",
                    help="do not send this kind (repeat)")
    ap.add_argument("--delay", type=float, default=0.0, help="seconds before the first round")
    a = ap.parse_args(argv)
    first = {}
    for ch, data in bench.lcm_events(os.path.join(a.run, "run.lcm")):
        if ch in ("RIG_CALIBRATION", "RS16_MSOP", "IMU_MTI30") and ch not in first:
            first[ch] = data
        if len(first) == 3:
            break
    cal, msop, imu = first["RIG_CALIBRATION"], first["RS16_MSOP"], first["IMU_MTI30"]
    foreign = foreign_calibration(cal, a.name)
    check = bench.decode_calibration(foreign)
    assert check["rig_name"] == a.name and \
        check["pose.mti30.q_rig_sensor_wxyz"] == (1.0, 0.0, 0.0, 0.0), check
    rng = random.Random(7)
    kinds = [
        ("foreign_calibration", "RIG_CALIBRATION", lambda: foreign),
        ("random_calibration", "RIG_CALIBRATION", lambda: rng.randbytes(len(cal))),
        ("truncated_calibration", "RIG_CALIBRATION", lambda: cal[:len(cal) // 2]),
        ("random_msop", "RS16_MSOP", lambda: rng.randbytes(len(msop))),
        ("truncated_msop", "RS16_MSOP", lambda: msop[:600]),
        ("wrong_size_msop", "RS16_MSOP", lambda: wrong_size_msop(msop, 1000)),
        ("random_difop", "RS16_DIFOP", lambda: rng.randbytes(len(msop))),
        ("random_imu", "IMU_MTI30", lambda: rng.randbytes(len(imu))),
        ("truncated_imu", "IMU_MTI30", lambda: imu[:len(imu) - 3]),
        ("not_lcm", None, lambda: rng.randbytes(300)),
    ]
    kinds = [k for k in kinds if k[0] not in a.skip]
    sent = {k: 0 for k, _, _ in kinds}
    stats = {"datagrams": 0, "bytes": 0}
    group = (os.environ.get("LCM_GROUP", "239.255.76.67"), int(os.environ.get("LCM_PORT", 7667)))
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 1)
    if os.environ.get("INTRUDER_ADDR"):
        sock.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_IF,
                        socket.inet_aton(os.environ["INTRUDER_ADDR"]))
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    seq = 0
    end_delay = time.monotonic() + a.delay
    while not stop and time.monotonic() < end_delay:
        time.sleep(0.05)
    while not stop:
        for kind, channel, make in kinds:
            body = make()
            d = lcm_datagram(seq, channel, body) if channel else body
            seq += 1
            try:
                sock.sendto(d, group)
            except OSError as e:
                print("intruder: %s: %s" % (kind, e), file=sys.stderr)
                continue
            sent[kind] += 1
            stats["datagrams"] += 1
            stats["bytes"] += len(d)
        time.sleep(a.period)
    report = dict(stats, sent=sent)
    print(json.dumps(report))
    if a.report:
        with open(a.report, "w") as f:
            json.dump(report, f, indent=2)
    return 0


# ---------------------------------------------------------------------------------------------
# docs/host.md's marked blocks

MARK = re.compile(r"^# host\.md: (rig|host)((?: [\w-]+)*)\s*$")


def host_md_blocks(path=os.path.join(REPO, "docs", "host.md")):
    """[(side, tags, text)] of every ```sh block whose first line is `# host.md: SIDE [TAG..]`."""
    blocks, cur, lines = [], None, open(path).read().split("\n")
    for line in lines:
        if cur is None:
            if line.strip() == "```sh":
                cur = []
            continue
        if line.strip() == "```":
            if cur:
                m = MARK.match(cur[0])
                if m:
                    blocks.append((m.group(1), set(m.group(2).split()), "\n".join(cur) + "\n"))
            cur = None
            continue
        cur.append(line)
    return blocks


def map_command(blocks, env):
    """The rigmap command of the `host map` block: (LCM URL, the other arguments but --live,
    --out and --idle-exit, which tools/bench gives)."""
    text = [t for side, tags, t in blocks if side == "host" and "map" in tags]
    assert len(text) == 1, "docs/host.md has %d `# host.md: host map` blocks" % len(text)
    def expand(w):
        return re.sub(r"\$\{?(\w+)\}?", lambda m: env.get(m.group(1), m.group(0)), w)
    words = [expand(w) for w in shlex.split(text[0], comments=True)]
    assert words and words[0] == "rigmap" and "--live" in words, words
    url, rest, i = None, [], 1
    while i < len(words):
        w = words[i]
        if w == "--lcm-url":
            url, i = words[i + 1], i + 2
        elif w in ("--out", "--idle-exit"):
            i += 2
        elif w == "--live":
            i += 1
        else:
            rest.append(w)
            i += 1
    assert url, "the map block gives no --lcm-url"
    return url, rest


# ---------------------------------------------------------------------------------------------
# The test

TIMING = re.compile(r"^(time_.*|.*_time_s|wall_s|cpu_s|real_time_factor|scans_per_s|"
                    r"peak_rss_kb)$")
# Totals about what the mapper was given rather than what it made of it: the input's name, and
# events of channels the live mapper does not subscribe to (RIG_HEALTH, SAAVE_*, ... are in
# rigd's log): checked apart, as events less other_events.
INPUT_KEYS = {"input", "events", "other_events"}


def diff_json(a, b, where=""):
    """Paths where two summaries differ, timings aside."""
    out = []
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if TIMING.match(k) or (where == "totals." and k in INPUT_KEYS):
                continue
            if k not in a or k not in b:
                out.append("%s%s: only in %s" % (where, k, "live" if k in a else "offline"))
            else:
                out += diff_json(a[k], b[k], where + k + ".")
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append("%s: %d against %d items" % (where, len(a), len(b)))
        for i, (x, y) in enumerate(zip(a, b)):
            out += diff_json(x, y, "%s%d." % (where, i))
    elif a != b:
        out.append("%s: %r against %r" % (where.rstrip("."), a, b))
    return out


class Failures:
    def __init__(self):
        self.list = []

    def check(self, ok, what):
        print(("  ok    " if ok else "  FAIL  ") + what)
        if not ok:
            self.list.append(what)
        return ok


def summary(d):
    return json.load(open(os.path.join(d, "summary.json")))


def link_untouched(f, tot, what):
    for ch, l in tot.get("link", {}).items():
        f.check(l["missing"] == 0 and l["restarts"] == 0 and l["late"] == 0 and
                l["duplicates"] == 0,
                "%s: link %s: missing %d, restarts %d, late %d, duplicates %d (all 0)" %
                (what, ch, l["missing"], l["restarts"], l["late"], l["duplicates"]))
    f.check(tot.get("degraded") is False, "%s: not degraded (%s)" %
            (what, "; ".join(tot.get("degraded_reasons", []))))


def same_outputs(f, live, offline, what):
    for name in bench.OUTPUT_FILES:
        a, b = os.path.join(live, name), os.path.join(offline, name)
        same = os.path.exists(a) and os.path.exists(b) and \
            open(a, "rb").read() == open(b, "rb").read()
        f.check(same, "%s: live %s is the offline bytes" % (what, name))


class Setup:
    """The test's link: namespace prefix, subnet, and the bench runs on it."""

    def __init__(self, build, work):
        self.build, self.work = build, work
        pid = os.getpid()
        self.prefix = "tmt%d" % (pid % 100000)
        self.subnet = "10.%d.%d" % (200 + pid % 50, (pid // 50) % 250)
        self.env = {"RIG_IF": "eth1", "HOST_IF": "eth0", "RIG_ADDR": self.subnet + ".1",
                    "HOST_ADDR": self.subnet + ".2"}

    def bench(self, name, run, setups, url, rigmap_args, extra=()):
        out = os.path.join(self.work, name)
        cmd = [os.path.join(REPO, "tools", "bench"), run, "--out", out, "--netns",
               "--ns-prefix", self.prefix, "--ns-subnet", self.subnet,
               "--rigd", os.path.join(self.build, "firmware", "rigd"),
               "--rigreplay", os.path.join(self.build, "tools", "rigreplay", "rigreplay"),
               "--rigmap", os.path.join(self.build, "host", "app", "rigmap"),
               "--live-map", os.path.join(out, "live"),
               "--offline-map", os.path.join(out, "offline"),
               "--host-lcm-url", url, "--idle-exit", "2"]
        for side, path in setups.items():
            cmd += ["--ns-setup", "%s=%s" % (side, path)]
        cmd += ["--rigmap-arg=" + x for x in rigmap_args] + list(extra)
        t0 = time.monotonic()
        with open(os.path.join(self.work, name + ".log"), "w") as log:
            rc = subprocess.run(cmd, cwd=REPO, stdout=log, stderr=subprocess.STDOUT).returncode
        report = {}
        try:
            report = json.load(open(os.path.join(out, "bench.json")))
        except (OSError, ValueError):
            pass
        print("%s: tools/bench exit %d in %.0f s (%s.log)" % (name, rc, time.monotonic() - t0,
                                                               os.path.join(self.work, name)))
        return out, rc, report


def write_script(path, blocks, side, tags):
    with open(path, "w") as f:
        for s, t, text in blocks:
            if s == side and t <= tags:
                f.write(text)
    return path


def main(argv):
    if argv[:1] == ["intrude"]:
        return intrude(argv[1:])
    ap = argparse.ArgumentParser(prog="two_machine_test.py")
    ap.add_argument("build", help="the build folder (CMAKE_BINARY_DIR)")
    ap.add_argument("--keep", help="work in DIR and keep it (default: a temporary folder)")
    a = ap.parse_args(argv)
    why = bench.NetnsLink.available()
    if why is None and not shutil.which("nft"):
        why = "no nft (apt install nftables)"
    if why is None and not shutil.which("lcm-logger"):
        why = "no lcm-logger (apt install liblcm-bin)"
    if why is None:
        probe = "tmtprobe%d" % os.getpid()
        r = subprocess.run(["ip", "netns", "add", probe], capture_output=True, text=True)
        if r.returncode != 0:
            why = "cannot make a network namespace: " + r.stderr.strip()
        else:
            subprocess.run(["ip", "netns", "del", probe])
    if why:
        print("two_machine_test: skipped: " + why)
        return SKIP
    build = os.path.abspath(a.build)
    for rel in ("firmware/rigd", "tools/rigreplay/rigreplay", "tools/rigsim/rigsim",
                "host/app/rigmap"):
        if not os.access(os.path.join(build, rel), os.X_OK):
            print("two_machine_test: %s not built" % os.path.join(build, rel))
            return 1
    work = os.path.abspath(a.keep) if a.keep else "/tmp/tumble_two_machine_%d" % os.getpid()
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    rig = Setup(build, work)
    f = Failures()
    t_start = time.monotonic()
    saved = {}
    try:
        return run_test(rig, f, saved)
    finally:
        for path, value in saved.items():  # the sysctl blocks changed the machine's values
            with open(path, "w") as fh:
                fh.write(value)
        print("two_machine_test: %.0f s, %d failed" % (time.monotonic() - t_start, len(f.list)))
        for x in f.list:
            print("  failed: " + x)
        if not a.keep and not f.list:
            shutil.rmtree(work, ignore_errors=True)
        elif not a.keep:
            print("two_machine_test: kept %s" % work)


def run_test(rig, f, saved):
    work = rig.work
    run = os.path.join(work, "run")
    r = subprocess.run([os.path.join(rig.build, "tools", "rigsim", "rigsim"), "tigs", "--seed",
                        str(RUN_SEED), "--duration", str(RUN_S), "--lcm", "--out", run],
                       capture_output=True, text=True)
    if r.returncode != 0:
        f.check(False, "rigsim: %s" % r.stderr[-500:])
        return 1
    rig_name = bench.first_calibration(os.path.join(run, "run.lcm"))["rig_name"]

    blocks = host_md_blocks()
    f.check(any(s == "rig" for s, _, _ in blocks) and any(s == "host" for s, _, _ in blocks),
            "docs/host.md has marked rig and host blocks")
    map_env = dict(rig.env, RIG_NAME=rig_name, MAP_DIR=os.path.join(work, "map"))
    url, rigmap_args = map_command(blocks, map_env)
    f.check(url == bench.HOST_LCM_URL,
            "docs/host.md's rigmap URL is tools/bench's for the host (%s)" % url)
    # The receive buffers: the kernel's, shared by the namespaces (read-only inside them).
    for path in ("/proc/sys/net/core/rmem_max", "/proc/sys/net/core/rmem_default"):
        saved[path] = open(path).read()
    for s, tags, text in blocks:
        if "sysctl" in tags:
            r = subprocess.run(["sh", "-ex", "-c", text], cwd=REPO, capture_output=True,
                               text=True)
            f.check(r.returncode == 0, "docs/host.md's sysctl block: %s" % r.stderr.strip())
    rig_sh = write_script(os.path.join(work, "rig.sh"), blocks, "rig", set())
    host_sh = write_script(os.path.join(work, "host.sh"), blocks, "host", set())
    host_fw_sh = write_script(os.path.join(work, "host-firewall.sh"), blocks, "host",
                              {"firewall"})
    intruder = "/usr/bin/python3 %s intrude --run %s --report \"$BENCH_OUT/intruder.json\"" % (
        os.path.abspath(__file__), run)

    # 1. Lossless.
    out, rc, rep = rig.bench("lossless", run, {"rig": rig_sh, "host": host_sh}, url, rigmap_args)
    live, offline = os.path.join(out, "live"), os.path.join(out, "offline")
    if not f.check(os.path.exists(os.path.join(live, "summary.json")),
                   "lossless: rigmap --live wrote its outputs"):
        return 1
    nft = rep.get("netns", {}).get("nft", {})
    f.check(rep.get("netns", {}).get("link_lost_packets") == 0,
            "lossless: the link lost nothing (nft: rig sent %s, host got %s)" %
            (nft.get("rig", {}).get("rig_sent"), nft.get("host", {}).get("host_arrived_rig")))
    same_outputs(f, live, offline, "lossless")
    sl, so = summary(live), summary(offline)
    d = diff_json(sl, so)
    f.check(not d, "lossless: the summaries agree but for timings and input (%s)" %
            "; ".join(d[:8]))
    tl, to = sl["totals"], so["totals"]
    f.check(tl["events"] - tl["other_events"] == to["events"] - to["other_events"],
            "lossless: the same events of the mapped channels (%d)" %
            (tl["events"] - tl["other_events"]))
    link_untouched(f, tl, "lossless")
    f.check(tl.get("rig_identity", "").find(rig_name) >= 0,
            "lossless: bound to %s (%s)" % (rig_name, tl.get("rig_identity")))
    s2e_lossless = rep.get("live_vs_offline", {}).get("start_to_end", {}).get("offline", {})

    # 2. An intruder on the link, no firewall.
    out, rc, rep = rig.bench("intruder", run, {"rig": rig_sh, "host": host_sh}, url, rigmap_args,
                             ["--ns-intruder", intruder])
    live, offline = os.path.join(out, "live"), os.path.join(out, "offline")
    sent = {}
    try:
        sent = json.load(open(os.path.join(out, "intruder.json")))["sent"]
    except (OSError, ValueError, KeyError):
        pass
    f.check(sent.get("foreign_calibration", 0) > 10, "intruder: sent %s" % sent)
    if os.path.exists(os.path.join(live, "summary.json")):
        same_outputs(f, live, offline, "intruder")
        tl = summary(live)["totals"]
        w = tl.get("warnings", {})
        f.check(tl.get("calibration_foreign") == sent.get("foreign_calibration"),
                "intruder: calibration_foreign %s = foreign calibrations sent %s" %
                (tl.get("calibration_foreign"), sent.get("foreign_calibration")))
        undecodable = sum(sent.get(k, 0) for k in (
            "random_calibration", "truncated_calibration", "random_msop", "truncated_msop",
            "random_imu", "truncated_imu"))
        f.check(w.get("decode") == undecodable,
                "intruder: warnings.decode %s = undecodable messages sent %d" %
                (w.get("decode"), undecodable))
        refused = sent.get("wrong_size_msop", 0) + sent.get("random_difop", 0)
        got = w.get("bad-packet", 0) + tl.get("far_time_dropped", 0) + w.get("time-backwards", 0)
        f.check(got == refused,
                "intruder: bad-packet %d + far_time_dropped %d + time-backwards %d = wrong-size "
                "MSOP and bad DIFOP sent %d" % (w.get("bad-packet", 0),
                                                tl.get("far_time_dropped", 0),
                                                w.get("time-backwards", 0), refused))
        f.check(rig_name in tl.get("rig_identity", ""),
                "intruder: still bound to %s (%s)" % (rig_name, tl.get("rig_identity")))
        link_untouched(f, tl, "intruder")
    else:
        f.check(False, "intruder: rigmap --live wrote its outputs (see %s.log)" % out)

    # 3. The intruder again, with docs/host.md's firewall on the host.
    out, rc, rep = rig.bench("firewall", run, {"rig": rig_sh, "host": host_fw_sh}, url,
                             rigmap_args, ["--ns-intruder", intruder])
    live, offline = os.path.join(out, "live"), os.path.join(out, "offline")
    sent = {}
    try:
        rep_i = json.load(open(os.path.join(out, "intruder.json")))
        sent = rep_i["sent"]
    except (OSError, ValueError, KeyError):
        rep_i = {}
    host_nft = rep.get("netns", {}).get("nft", {}).get("host", {})
    dropped = host_nft.get("not the rig's", {}).get("packets")
    f.check(dropped == rep_i.get("datagrams") and dropped,
            "firewall: the rule dropped %s datagrams, the intruder sent %s" %
            (dropped, rep_i.get("datagrams")))
    if os.path.exists(os.path.join(live, "summary.json")):
        same_outputs(f, live, offline, "firewall")
        tl = summary(live)["totals"]
        w = tl.get("warnings", {})
        f.check(tl.get("calibration_foreign") == 0 and not w.get("decode") and
                not w.get("bad-packet"),
                "firewall: nothing foreign arrived (calibration_foreign %s, decode %s, "
                "bad-packet %s)" % (tl.get("calibration_foreign"), w.get("decode"),
                                     w.get("bad-packet")))
        link_untouched(f, tl, "firewall")
    else:
        f.check(False, "firewall: rigmap --live wrote its outputs (see %s.log)" % out)

    # 4. 2 % of the datagrams dropped on the host.
    out, rc, rep = rig.bench("drop2", run, {"rig": rig_sh, "host": host_sh}, url, rigmap_args,
                             ["--host-drop", "2"])
    live = os.path.join(out, "live")
    if os.path.exists(os.path.join(live, "summary.json")):
        tl = summary(live)["totals"]
        share = rep.get("netns", {}).get("host_dropped_share")
        f.check(tl.get("degraded") is True and tl.get("scans_processed", 0) > 0,
                "drop2: degraded, %s scans mapped (%s)" %
                (tl.get("scans_processed"), "; ".join(tl.get("degraded_reasons", []))))
        f.check(share is not None and abs(tl.get("link_missing_share", -1) - share) < 0.006,
                "drop2: link_missing_share %.4f against the share nft dropped %s" %
                (tl.get("link_missing_share", -1), share))
        # the lossless reference: the same run's rigd log mapped offline
        s2e = rep.get("live_vs_offline", {}).get("start_to_end", {})
        live_t = s2e.get("live", {}).get("translation_m")
        ref = s2e.get("offline", {}).get("translation_m")
        f.check(live_t is not None and ref is not None and live_t <= 2 * ref + 0.05,
                "drop2: start-to-end %s m <= 2 x lossless %s m + 0.05 (lossless run's: %s m)" %
                (live_t, ref, s2e_lossless.get("translation_m")))
    else:
        f.check(False, "drop2: rigmap --live wrote its outputs (see %s.log)" % out)
    return 1 if f.list else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
