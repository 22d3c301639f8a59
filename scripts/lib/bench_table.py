"""Turns the benchmark outputs in a folder into BENCHMARKS.md and a JSON list of figures.

Each figure: name, value, unit, command, machine (and a note). Used by scripts/bench, which leaves in the folder:
the Google Benchmark JSON of each program (NAME.json, its command in NAME.cmd), hop/*.json (bench_dds_hop, one per
payload x transport x path), realtime/ and lap/ (kart up: report.json, stderr.txt, cmd) and machine.json."""
import glob
import json
import math
import os
import platform
import re
import sys

TRANSPORTS = ("data-sharing", "shm", "udp")
TRANSPORT_TEXT = {"data-sharing": "data-sharing (single_host.xml)", "shm": "shared memory (bench_shm_only.xml)",
                  "udp": "UDP loopback (udp_loopback.xml)"}
PAYLOADS = ("cloud", "grid_200x200", "grid_401x201", "grid_400x400")
PATHS = ("raw", "typed", "participant")
HOP_TARGET = 1.2       # typed hop p50 <= 1.2 x the raw floor
E2E_TARGET_US = 5000   # end to end p99
E2E_MIN_REVOLUTIONS = 1000


def load_machine(folder):
    path = os.path.join(folder, "machine.json")
    if os.path.exists(path):
        with open(path) as f:
            return json.load(f)
    cpu = "unknown cpu"
    with open("/proc/cpuinfo") as f:
        for line in f:
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    return {"host": platform.node(), "cpu": cpu, "nproc": os.cpu_count(),
            "kernel": platform.system() + " " + platform.release(), "date": "unknown", "load_average": "unknown"}


def machine_text(m):
    return (f"{m['host']}: {m['cpu']}, nproc {m['nproc']}, {m['kernel']}, {m['date']}, "
            f"load average at start {m['load_average']}")


def load(folder, name):
    path = os.path.join(folder, name + ".json")
    if not os.path.exists(path):
        return None, None
    with open(path) as f:
        data = json.load(f)
    with open(os.path.join(folder, name + ".cmd")) as f:
        cmd = f.read().strip()
    return data, cmd


def read_text(path):
    if not os.path.exists(path):
        return ""
    with open(path) as f:
        return f.read()


def fit(xs, ys):
    """Least squares y = a + b x; R^2; and the exponent k of y ~ x^k (least squares on log y against log x over
    every size: one noisy size moves it less than a ratio of two)."""
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    b = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx if sxx else 0.0
    a = my - b * mx
    ss_tot = sum((y - my) ** 2 for y in ys)
    ss_res = sum((y - a - b * x) ** 2 for x, y in zip(xs, ys))
    r2 = 1.0 - ss_res / ss_tot if ss_tot else 1.0
    k = 0.0
    if all(x > 0 for x in xs) and all(y > 0 for y in ys):
        lx, ly = [math.log(x) for x in xs], [math.log(y) for y in ys]
        mlx, mly = sum(lx) / n, sum(ly) / n
        slxx = sum((x - mlx) ** 2 for x in lx)
        k = sum((x - mlx) * (y - mly) for x, y in zip(lx, ly)) / slxx if slxx else 0.0
    return a, b, r2, k


def main(folder, json_out, md_out):
    figures = []
    mach_info = load_machine(folder)
    mach = machine_text(mach_info)
    root = os.path.dirname(os.path.abspath(md_out)) + "/"
    repo_root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))) + "/"

    def short(cmd):
        return cmd.replace(repo_root, "").replace(root, "")

    def add(name, value, unit, command, note=""):
        fig = {"name": name, "value": value, "unit": unit, "command": short(command), "machine": mach, "note": note}
        figures.append(fig)
        return fig

    # --- Google Benchmark programs -------------------------------------------------------------------------------
    gbench = {}
    for group in ("decode", "perception", "planner", "can", "sim", "dds_codec"):
        data, cmd = load(folder, group)
        if not data:
            continue
        gbench[group] = (data, cmd)
        for b in data.get("benchmarks", []):
            if b.get("run_type") == "aggregate" and b.get("aggregate_name") != "median":
                continue
            if b.get("run_type") == "iteration" and b.get("repetitions", 1) > 1:
                continue  # the median of the repetitions stands for them
            name = group + ": " + b["name"]
            unit = b.get("time_unit", "ns")
            add(name + " (cpu time)", round(b["cpu_time"], 3), unit, cmd)
            for key, value in b.items():
                if key in ("items_per_second",):
                    add(name + " items/s", round(value, 1), "1/s", cmd)
                elif key == "ns_per_point":
                    # Google Benchmark stores a time counter in seconds.
                    add(name + " ns per point", round(value * 1e9 if value < 1e-3 else value, 2), "ns", cmd)
                elif re.match(r"^(.*_p50_us|.*_p99_us|p50_us|p99_us|max_us)$", key):
                    add(name + " " + key, round(value, 3), "us", cmd)

    def codec_us(name_prefix):
        """CPU time (us) of a bench_dds_codec benchmark by name prefix: the work of one core (on a shared machine
        the wall time also holds the time other processes had the core)."""
        data = gbench.get("dds_codec", (None, None))[0]
        if not data:
            return None
        for b in data.get("benchmarks", []):
            if b["name"].startswith(name_prefix) and b.get("run_type") == "iteration":
                scale = {"ns": 1e-3, "us": 1.0, "ms": 1e3}[b.get("time_unit", "ns")]
                return b["cpu_time"] * scale
        return None

    # --- DDS hops ------------------------------------------------------------------------------------------------
    hops = {}
    for path in sorted(glob.glob(os.path.join(folder, "hop", "*.json"))):
        with open(path) as f:
            h = json.load(f)
        hops[(h["payload"], h["transport"], h["path"])] = h
        base = f"dds hop: {h['payload']}, {h['transport']}, {h['path']}"
        for q in ("p50", "p99", "max"):
            add(f"{base}: one-way {q}", h["one_way_us"][q], "us", h["command"])
        add(f"{base}: serialized bytes", h["serialized_bytes"], "B", h["command"])
        add(f"{base}: samples", h["samples"], "", h["command"], f"{h['warmup']} warm-up, {h['lost']} lost")
    ratios = {}
    for payload in PAYLOADS:
        for transport in TRANSPORTS:
            raw = hops.get((payload, transport, "raw"))
            for path in ("typed", "participant"):
                h = hops.get((payload, transport, path))
                if not raw or not h:
                    continue
                for q in ("p50", "p99"):
                    r = round(h["one_way_us"][q] / raw["one_way_us"][q], 3)
                    ratios[(payload, transport, path, q)] = r
                    add(f"dds hop: {payload}, {transport}, {path} / raw floor, one-way {q}", r, "x", h["command"])

    def hop_bound(payload, transport, path):
        """What the extra time of a path over the floor is made of, from bench_dds_codec (one core)."""
        idx = PAYLOADS.index(payload)
        h, raw = hops[(payload, transport, path)], hops[(payload, transport, "raw")]
        extra = h["one_way_us"]["p50"] - raw["one_way_us"]["p50"]
        parts = []
        ser_t, ser_r = codec_us(f"BM_Serialize/payload:{idx}/typed:1"), codec_us(f"BM_Serialize/payload:{idx}/typed:0")
        de_t, de_r = codec_us(f"BM_Deserialize/payload:{idx}/typed:1"), codec_us(f"BM_Deserialize/payload:{idx}/typed:0")
        if None not in (ser_t, ser_r, de_t, de_r):
            parts.append(f"serialize + deserialize of the bounded type {ser_t + de_t:.0f} us vs "
                         f"{ser_r + de_r:.0f} us for the opaque copy")
        if path == "participant":
            to_m, from_m, box = (codec_us(f"BM_ToMsg/payload:{idx}"), codec_us(f"BM_FromMsg/payload:{idx}"),
                                 codec_us(f"BM_MailboxCopy/payload:{idx}"))
            if None not in (to_m, from_m, box):
                parts.append(f"to_msg {to_m:.0f} us + from_msg {from_m:.0f} us + the listener's mailbox copy "
                             f"{box:.0f} us, plus a thread hand-off")
        return f"{extra:+.0f} us per hop over the floor; outside the transport (one core): " + "; ".join(parts)

    # --- end to end ----------------------------------------------------------------------------------------------
    e2e = {}
    for run, what in (("realtime", "real time"), ("lap", "lockstep")):
        d = os.path.join(folder, run)
        cmd = read_text(os.path.join(d, "cmd")).strip()
        if not cmd:
            continue
        if os.path.exists(os.path.join(d, "report.json")):
            with open(os.path.join(d, "report.json")) as f:
                rep = json.load(f)
            add(f"{run}: sensor-to-command latency p50 (simulator's view)", rep["latency_ms"]["p50"], "ms", cmd)
            add(f"{run}: sensor-to-command latency p99 (simulator's view)", rep["latency_ms"]["p99"], "ms", cmd)
            if rep.get("frames") is not None:
                add(f"{run}: revolutions sent (simulator)", rep["frames"], "", cmd,
                    f"{rep.get('frames_dropped', 0)} without an answer")
            if run == "lap" and rep.get("wall_time_s"):
                add("lap: simulated seconds per wall-clock second (lockstep)",
                    round(rep["sim_time_s"] / rep["wall_time_s"], 2), "s/s", cmd)
        for line in read_text(os.path.join(d, "stderr.txt")).splitlines():
            m = re.search(r"latency last packet of a revolution -> CAN frame over (\d+) samples: "
                          r"p50 (\d+) us, p99 (\d+) us, max (\d+) us", line)
            c = re.search(r"latency command sample in -> CAN frame written over (\d+) samples: "
                          r"p50 (\d+) us, p99 (\d+) us, max (\d+) us", line)
            if c:
                add(f"{run}: command sample in -> CAN frame written p50 (driver)", int(c.group(2)), "us", cmd)
                add(f"{run}: command sample in -> CAN frame written p99 (driver)", int(c.group(3)), "us", cmd)
            if m:
                n = int(m.group(1))
                add(f"{run}: last packet of a revolution -> CAN frame, revolutions measured (driver)", n, "", cmd)
                for i, q in ((2, "p50"), (3, "p99"), (4, "max")):
                    add(f"{run}: last packet of a revolution -> CAN frame {q} (driver)", int(m.group(i)), "us", cmd)
                e2e[run] = {"n": n, "p50": int(m.group(2)), "p99": int(m.group(3)), "max": int(m.group(4)),
                            "cmd": short(cmd), "what": what}

    # --- scaling -------------------------------------------------------------------------------------------------
    # (group, benchmark family, x counter, x name, [(stage counter, expected)]); expected: "linear" or "flat".
    series_specs = [
        ("perception", "BM_PerceptionScalePoints", "points", "points",
         [("crop_p50_us", "linear"), ("ground_p50_us", "linear"), ("flatten_p50_us", "linear"),
          ("total_p50_us", "mixed")]),
        ("perception", "BM_PerceptionScaleCells", "cells", "cells",
         [("blur_p50_us", "linear"), ("flatten_p50_us", "mixed"), ("crop_p50_us", "flat"),
          ("total_p50_us", "mixed")]),
        ("planner", "BM_PlanScaleGrid", "cells", "cells", [("p50_us", "flat")]),
        ("planner", "BM_PlanScaleExpansions", "steps", "expansions", [("p50_us", "linear")]),
    ]
    expected_text = {
        ("BM_PerceptionScalePoints", "crop_p50_us"): "O(points): one pass",
        ("BM_PerceptionScalePoints", "ground_p50_us"): "O(points): fixed sample + one inlier pass",
        ("BM_PerceptionScalePoints", "flatten_p50_us"): "O(points) + O(cells) clear",
        ("BM_PerceptionScalePoints", "total_p50_us"): "O(points) + fixed blur (grid fixed)",
        ("BM_PerceptionScaleCells", "blur_p50_us"): "O(cells): separable kernel of fixed width in cells",
        ("BM_PerceptionScaleCells", "flatten_p50_us"): "O(cells) clear + O(points)",
        ("BM_PerceptionScaleCells", "crop_p50_us"): "O(points), independent of the grid",
        ("BM_PerceptionScaleCells", "total_p50_us"): "O(cells) + fixed point work",
        ("BM_PlanScaleGrid", "p50_us"): "O(expansions x window), independent of the grid",
        ("BM_PlanScaleExpansions", "p50_us"): "O(expansions x window)",
    }
    scaling_rows = []
    for group, family, xkey, xname, stages in series_specs:
        data, cmd = gbench.get(group, (None, None))
        if not data:
            continue
        runs = [b for b in data.get("benchmarks", []) if b["name"].startswith(family + "/")
                and b.get("run_type") == "iteration"]
        runs.sort(key=lambda b: b.get(xkey, 0))
        if len(runs) < 3:
            continue
        xs = [float(b[xkey]) for b in runs]
        for stage, expected in stages:
            ys = [float(b[stage]) for b in runs]
            a, slope, r2, k = fit(xs, ys)
            x_ratio, y_ratio = xs[-1] / xs[0], (ys[-1] / ys[0] if ys[0] > 0 else float("inf"))
            if expected == "linear":
                ok = 0.75 <= k <= 1.3
                verdict = "linear" if ok else ("sub-linear (a fixed cost dominates)" if k < 0.75 else "super-linear")
            elif expected == "mixed":  # a fixed part and a linear part: no verdict, the slope is the figure
                verdict = "fixed + linear parts"
            else:
                ok = abs(k) <= 0.25
                verdict = "flat" if ok else f"grows (x^{k:.2f})"
            per_unit_ns = slope * 1e3
            name = f"scaling: {family} {stage}"
            add(f"{name} per {xname[:-1]} (fitted slope)", round(per_unit_ns, 4), "ns", cmd,
                f"expected {expected_text.get((family, stage), expected)}; R^2 {r2:.3f}")
            add(f"{name} exponent k (t ~ {xname}^k, log-log fit)", round(k, 3), "", cmd)
            add(f"{name} ratio largest/smallest", round(y_ratio, 2), "x", cmd, f"for {x_ratio:.1f} x the {xname}")
            scaling_rows.append(
                f"| {group} `{family}` {stage.replace('_p50_us', '')} | {xname} {int(xs[0]):,}..{int(xs[-1]):,} | "
                f"{expected_text.get((family, stage), expected)} | "
                + ", ".join(f"{y:.1f}" for y in ys) + f" | {per_unit_ns:.3g} ns/{xname[:-1]} (R^2 {r2:.3f}) | "
                f"{y_ratio:.2f} x for {x_ratio:.1f} x | {k:.2f} | {verdict} | `{short(cmd)}` |")

    # --- targets -------------------------------------------------------------------------------------------------
    def find(pattern):
        for fig in figures:
            if re.search(pattern, fig["name"]):
                return fig
        return None

    summary = []

    def verdict_row(what, value_text, target_text, ok, ratio, bound, command):
        v = "met" if ok else "**missed**"
        summary.append(f"| {what} | {value_text} | {target_text} | {v} ({ratio:.2f} x the target) | "
                       f"{'' if ok else bound} | `{command}` |")

    def target(what, pattern, limit, better, unit,
               bound="the stage figures below say which stage; the percentiles are wall-clock times, so on a shared "
                     "machine (see the load average) compare them with the benchmark's cpu time"):
        fig = find(pattern)
        if not fig:
            return
        value = fig["value"]
        ok = value >= limit if better == "higher" else value <= limit
        ratio = value / limit if limit else 0.0
        shown = f"{value:,.0f}" if value >= 1000 else f"{value:.3g}"
        verdict_row(what, f"{shown} {unit}", f"{'>=' if better == 'higher' else '<='} {limit:g} {unit}", ok, ratio,
                    bound, fig["command"])

    target("VLP-16 decoding, one core", r"^decode: BM_DecodePacket items/s", 200000, "higher", "packets/s",
           "the per-packet decode loop (see bench_lidar)")
    target("perception, VLP-16 frame, 200x200, fast path p50", r"cloud:0/cells:200/paper:0.* total_p50_us", 2000,
           "lower", "us")
    target("perception, VLP-16 frame, 200x200, fast path p99", r"cloud:0/cells:200/paper:0.* total_p99_us", 4000,
           "lower", "us")
    fast = find(r"cloud:0/cells:200/paper:0.* total_p50_us")
    paper = find(r"cloud:0/cells:200/paper:1.* total_p50_us")
    if fast and paper:
        add("perception: paper path / fast path, VLP-16 frame, 200x200, p50", round(paper["value"] / fast["value"], 2),
            "x", fast["command"])
        target("perception speed-up over the paper's path", r"paper path / fast path", 3.0, "higher", "x")
    target("planner + control, 400x400 grid, p99", r"planner: BM_PlanGridSize/400 p99_us", 50, "lower", "us")
    for transport in TRANSPORTS:
        for path, what in (("typed", "framework + bounded types"), ("participant", "as the participants use it")):
            r = ratios.get(("cloud", transport, path, "p50"))
            if r is None:
                continue
            h = hops[("cloud", transport, path)]
            raw = hops[("cloud", transport, "raw")]
            ok = r <= HOP_TARGET
            bound = (f"missed by {(r - HOP_TARGET) / HOP_TARGET * 100:.0f} % ({r:.2f} x the floor); "
                     + hop_bound("cloud", transport, path))
            verdict_row(f"cloud hop p50, {TRANSPORT_TEXT[transport]}, {what}",
                        f"{h['one_way_us']['p50']:.0f} us vs floor {raw['one_way_us']['p50']:.0f} us = {r:.2f} x",
                        f"<= {HOP_TARGET} x floor", ok, r / HOP_TARGET, bound, short(h["command"]))
    for run in ("realtime", "lap"):
        e = e2e.get(run)
        if not e:
            continue
        enough = e["n"] >= E2E_MIN_REVOLUTIONS
        ok = e["p99"] <= E2E_TARGET_US
        bound = (f"missed by {e['p99'] - E2E_TARGET_US} us; the chain is the DDS hops (cloud, grid, command: see the "
                 f"hop table) plus perception and the planner (see their p99 above) on 2 shared cores")
        what = f"end to end: last packet -> CAN frame, p99 ({e['what']}, {e['n']:,} revolutions"
        what += ")" if enough else f"; fewer than {E2E_MIN_REVOLUTIONS:,}: indicative only)"
        verdict_row(what, f"{e['p99']:,} us (p50 {e['p50']:,}, max {e['max']:,})", f"<= {E2E_TARGET_US} us", ok,
                    e["p99"] / E2E_TARGET_US, bound, e["cmd"])

    # --- output --------------------------------------------------------------------------------------------------
    with open(json_out, "w") as f:
        json.dump(figures, f, indent=1)

    hop_rows = []
    for payload in PAYLOADS:
        for transport in TRANSPORTS:
            cells = []
            have = False
            for path in PATHS:
                h = hops.get((payload, transport, path))
                if h:
                    have = True
                    s = h["one_way_us"]
                    cells.append(f"{s['p50']:.0f} / {s['p99']:.0f} / {s['max']:.0f}")
                else:
                    cells.append("-")
            if not have:
                continue
            any_h = next(hops[(payload, transport, p)] for p in PATHS if (payload, transport, p) in hops)
            rt = [ratios.get((payload, transport, p, q)) for p in ("typed", "participant") for q in ("p50", "p99")]
            rtext = [f"{x:.2f}" if x is not None else "-" for x in rt]
            hop_rows.append(f"| {payload} | {any_h['serialized_bytes']:,} | {TRANSPORT_TEXT[transport]} | "
                            + " | ".join(cells) + f" | {rtext[0]} / {rtext[1]} | {rtext[2]} / {rtext[3]} | "
                            f"{any_h['samples']:,} |")
    codec_rows = []
    for i, payload in enumerate(PAYLOADS):
        vals = [codec_us(p) for p in (f"BM_Serialize/payload:{i}/typed:0", f"BM_Serialize/payload:{i}/typed:1",
                                      f"BM_Deserialize/payload:{i}/typed:0", f"BM_Deserialize/payload:{i}/typed:1",
                                      f"BM_ToMsg/payload:{i}", f"BM_FromMsg/payload:{i}", f"BM_MailboxCopy/payload:{i}")]
        if all(v is None for v in vals):
            continue
        codec_rows.append(f"| {payload} | " + " | ".join("-" if v is None else f"{v:.1f}" for v in vals) + " |")
    e2e_rows = [f"| {e['what']} | {e['n']:,} | {e['p50']:,} | {e['p99']:,} | {e['max']:,} | `{e['cmd']}` |"
                for e in e2e.values()]
    elapsed = read_text(os.path.join(folder, "elapsed_s")).strip()
    hop_cmd = next((short(h["command"]) for h in hops.values()), "")

    lines = ["# Benchmarks", "",
             "Written by `scripts/bench` (do not edit by hand"
             + (f"; the whole run took {elapsed} s" if elapsed else "") + ").", "",
             f"Machine: {mach}.", "",
             "## Against the targets", "",
             "| figure | value | target | verdict | what bounds it (missed targets) | command |",
             "|---|---:|---|---|---|---|"] + summary
    if hop_rows:
        lines += ["", "## DDS hop between two processes", "",
                  "Ping-pong (`bench_dds_hop`): one process sends, a second one sends the sample back, one-way = "
                  "round trip / 2 over the samples after a warm-up; best effort, keep last 1 (the "
                  "`large_sensor_writer/reader` profiles of each file). **raw**: the floor, a Fast DDS "
                  "DataWriter/DataReader of an opaque type of exactly the same serialized bytes (one memcpy each "
                  "way); **typed**: the framework's Writer/ReaderHandle with the generated `kart_bounded` types; "
                  "**participant**: as the participants use it (to_msg, write, listener copy into a mailbox, worker "
                  "thread, from_msg). One-way p50 / p99 / max in us; ratios are typed or participant over raw. "
                  f"Command of each row: `{hop_cmd}` with its payload, path and profiles (every figure below names "
                  "its own).", "",
                  "| payload | bytes | transport | raw | typed | participant | typed/raw p50 / p99 | "
                  "participant/raw p50 / p99 | samples |",
                  "|---|---:|---|---:|---:|---:|---:|---:|---:|"] + hop_rows
    if codec_rows:
        data, cmd = gbench["dds_codec"]
        lines += ["", "### Outside the transport, per hop (one core)", "",
                  f"`{short(cmd)}`: CPU time in us.", "",
                  "| payload | serialize raw | serialize typed | deserialize raw | deserialize typed | to_msg | "
                  "from_msg | mailbox copy |", "|---|---:|---:|---:|---:|---:|---:|---:|"] + codec_rows
    if e2e_rows:
        lines += ["", "## End to end: last packet of a revolution -> CAN frame written (driver)", "",
                  "All participants as separate processes on this machine (`kart up --sim`).", "",
                  "| run | revolutions | p50 (us) | p99 (us) | max (us) | command |", "|---|---:|---:|---:|---:|---|"]
        lines += e2e_rows
    if scaling_rows:
        lines += ["", "## Scaling", "",
                  "p50 per frame (us) at each size, a least-squares line (its slope is the cost per unit), the ratio "
                  "between the largest and the smallest size, and the exponent k of t ~ n^k fitted on log t against "
                  "log n over every size (1 = linear, 0 = flat; a fixed cost pulls k below 1).", "",
                  "| stage | range | expected | p50 at each size (us) | per unit | ratio | k | verdict | command |",
                  "|---|---|---|---|---:|---:|---:|---|---|"] + scaling_rows
    lines += ["", "## Every figure", "", "| figure | value | unit | note | command |", "|---|---:|---|---|---|"]
    for fig in figures:
        lines.append(f"| {fig['name']} | {fig['value']} | {fig['unit']} | {fig['note']} | `{fig['command']}` |")
    with open(md_out, "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines[:lines.index("## Every figure")]))
    print(f"\n{len(figures)} figures -> {md_out}, {json_out}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], sys.argv[3])
