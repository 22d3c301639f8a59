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
            name = group + ": " + b["name"]
            unit = b.get("time_unit", "ns")
            add(name + " (cpu time)", round(b["cpu_time"], 3), unit, cmd)
            for key, value in b.items():
                if key in ("items_per_second",):
                    add(name + " items/s", round(value, 1), "1/s", cmd)
                elif re.match(r"^(p50|p99|total_p50|total_p99|.*_p50_us|.*_p99_us|p50_us|p99_us|ns_per_point|packets_per_s)$", key):
                    add(name + " " + key, round(value, 3), "us" if key.endswith("_us") else "", cmd)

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

    with open(json_out, "w") as f:
        json.dump(figures, f, indent=1)
    lines = ["# Benchmarks", "",
             "Written by `scripts/bench` (do not edit by hand). Machine: " + mach + ".", "",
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
