"""Turns the benchmark outputs in a folder into BENCHMARKS.md and a JSON list of figures.

Each figure: name, value, unit, command, machine. Used by scripts/bench."""
import json
import os
import platform
import re
import subprocess
import sys


def machine():
    cpu = "unknown cpu"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{platform.node()}: {cpu}, {os.cpu_count()} cores, {platform.system()} {platform.release()}"


def load(folder, name):
    path = os.path.join(folder, name + ".json")
    if not os.path.exists(path):
        return None, None
    with open(path) as f:
        data = json.load(f)
    with open(os.path.join(folder, name + ".cmd")) as f:
        cmd = f.read().strip()
    return data, cmd


def main(folder, json_out, md_out):
    figures = []
    mach = machine()

    def add(name, value, unit, command, note=""):
        figures.append({"name": name, "value": value, "unit": unit, "command": command, "machine": mach, "note": note})

    for group in ("decode", "perception", "planner", "can", "sim"):
        data, cmd = load(folder, group)
        if not data:
            continue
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

    lap_dir = os.path.join(folder, "lap")
    if os.path.exists(os.path.join(lap_dir, "report.json")):
        with open(os.path.join(lap_dir, "report.json")) as f:
            rep = json.load(f)
        with open(os.path.join(lap_dir, "cmd")) as f:
            cmd = f.read().strip()
        add("lap: sensor-to-command latency p50 (simulator's view)", rep["latency_ms"]["p50"], "ms", cmd)
        add("lap: sensor-to-command latency p99 (simulator's view)", rep["latency_ms"]["p99"], "ms", cmd)
        if rep.get("wall_time_s"):
            add("lap: simulated seconds per wall-clock second (lockstep)",
                round(rep["sim_time_s"] / rep["wall_time_s"], 2), "s/s", cmd)
        with open(os.path.join(lap_dir, "stderr.txt")) as f:
            for line in f:
                m = re.search(r"latency last packet of a revolution -> CAN frame over (\d+) samples: p50 (\d+) us, p99 (\d+) us, max (\d+) us", line)
                c = re.search(r"latency command sample in -> CAN frame written over (\d+) samples: p50 (\d+) us, p99 (\d+) us, max (\d+) us", line)
                if c:
                    add("lap: command sample in -> CAN frame written p50 (driver)", int(c.group(2)), "us", cmd)
                    add("lap: command sample in -> CAN frame written p99 (driver)", int(c.group(3)), "us", cmd)
                if m:
                    add("lap: last packet of a revolution -> CAN frame p50 (driver)", int(m.group(2)), "us", cmd)
                    add("lap: last packet of a revolution -> CAN frame p99 (driver)", int(m.group(3)), "us", cmd)
                    add("lap: last packet of a revolution -> CAN frame max (driver)", int(m.group(4)), "us", cmd)

    root = os.path.dirname(os.path.abspath(md_out)) + "/"
    for fig in figures:
        fig["command"] = fig["command"].replace(root, "")

    def find(pattern):
        for fig in figures:
            if re.search(pattern, fig["name"]):
                return fig
        return None

    summary = []

    def target(what, pattern, limit, better, unit, scale=1.0):
        fig = find(pattern)
        if not fig:
            return
        value = fig["value"] * scale
        ok = value >= limit if better == "higher" else value <= limit
        ratio = value / limit if limit else 0.0
        shown = f"{value:,.0f}" if value >= 1000 else f"{value:.3g}"
        summary.append(f"| {what} | {shown} {unit} | {'>=' if better == 'higher' else '<='} {limit:g} {unit} | "
                       f"{'met' if ok else 'missed'} ({ratio:.2f} x the target) | `{fig['command']}` |")

    target("VLP-16 decoding, one core", r"^decode: BM_DecodePacket items/s", 200000, "higher", "packets/s")
    target("perception, VLP-16 frame, 200x200, fast path p50", r"cloud:0/cells:200/paper:0.* total_p50_us", 2000, "lower", "us")
    target("perception, VLP-16 frame, 200x200, fast path p99", r"cloud:0/cells:200/paper:0.* total_p99_us", 4000, "lower", "us")
    fast = find(r"cloud:0/cells:200/paper:0.* total_p50_us")
    paper = find(r"cloud:0/cells:200/paper:1.* total_p50_us")
    if fast and paper:
        figures.append({"name": "perception: paper path / fast path, VLP-16 frame, 200x200, p50",
                        "value": round(paper["value"] / fast["value"], 2), "unit": "x", "command": fast["command"],
                        "machine": mach, "note": ""})
        target("perception speed-up over the paper's path", r"paper path / fast path", 3.0, "higher", "x")
    target("planner + control, 400x400 grid, p99", r"planner: BM_PlanGridSize/400 p99_us", 50, "lower", "us")
    target("end to end: last packet -> CAN frame, p99 (lockstep lap)", r"last packet of a revolution -> CAN frame p99", 5000, "lower", "us")

    with open(json_out, "w") as f:
        json.dump(figures, f, indent=1)
    lines = ["# Benchmarks", "",
             "Written by `scripts/bench` (do not edit by hand). Machine: " + mach + ".", "",
             "## Against the targets", "",
             "| figure | value | target | verdict | command |", "|---|---:|---|---|---|"] + summary + ["",
             "## Every figure", "",
             "| figure | value | unit | command |", "|---|---:|---|---|"]
    for fig in figures:
        lines.append(f"| {fig['name']} | {fig['value']} | {fig['unit']} | `{fig['command']}` |")
    with open(md_out, "w") as f:
        f.write("\n".join(lines) + "\n")
    for fig in figures:
        print(f"{fig['name']:<90} {fig['value']:>14} {fig['unit']}")
    print(f"\n{len(figures)} figures -> {md_out}, {json_out}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], sys.argv[3])
