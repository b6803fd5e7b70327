#!/usr/bin/env python3
"""Mutation test of the world and sweep parsers, as a hostile user would try them.

Makes COUNT mutated world and sweep files from the shipped ones (deleted,
duplicated and retyped keys, extreme numbers, YAML bombs, garbage bytes,
special files), runs `formation check FILE` on each world and
`formation sweep FILE --dry-run` on each sweep with a time-out and a memory
limit, and counts the outcomes:

  crash    killed by a signal, or a sanitizer report
  hang     still running at the time-out
  memory   std::bad_alloc (or any out-of-memory text) reached the user
  unclean  exit 1 but not one line "formation: error: ...", or another exit code
  error    a clean one-line error and exit 1
  ok       accepted (exit 0)

  scripts/mutate_worlds.py [--count N] [--seed S] [--formation PATH] [--timeout S]
                           [--keep DIR] [--jobs J]

Exits 1 when there is a crash, a hang, a memory failure or an unclean error.
Deterministic for a given seed; the bad cases are kept in --keep DIR.
"""
import argparse
import concurrent.futures
import os
import random
import re
import resource
import shutil
import stat
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

EXTREMES = [
    "0", "-0", "-1", "1e308", "-1e308", "1.8e308", "5e-324", "1e-300", "1e-9", "1e300", "1e9", "1e5",
    "2147483647", "2147483648", "-2147483649", "4294967295", "4294967296", "9223372036854775807",
    "9223372036854775808", "18446744073709551616", "1e18", "nan", ".nan", "inf", "-inf", ".inf",
    "0x10", "1_000", "1,5", "3.", ".", "-", "+", "e", "1e", "pi/0", "0*pi", "2^1024", "1/3",
    "pi*0.5", "pi/180*30", "((((pi))))", "sin(1)", "a=1", "1?2:3", "_pi",
]


def long_number(rng):
    kind = rng.randrange(4)
    if kind == 0:
        return "1" * rng.choice([400, 30000, 100000])
    if kind == 1:
        return "0." + "0" * rng.choice([400, 30000]) + "1"
    if kind == 2:
        return "*".join(["2"] * rng.choice([200, 15000])) + "*pi"
    return "(" * 5000 + "1" + ")" * 5000


RETYPES = ["[1, 2]", "{a: 1}", "abc", "true", "null", "~", "''", "[]", "{}", "[[[[1]]]]", "!!binary AAAA",
           "&x 1", "*undefined", "|\n  text"]

NUMBER = re.compile(r"(?<![\w.])-?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?(?:\*?pi(?:/\d+)?)?(?![\w.])")
KEY = re.compile(r"^(\s*-?\s*)([A-Za-z_][\w]*):")


def bomb(depth, width):
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    for i in range(1, depth):
        lines.append("a%d: &a%d [%s]" % (i, i, ", ".join(["*a%d" % (i - 1)] * width)))
    return lines


def mutate_text(text, rng, is_sweep):
    lines = text.split("\n")
    kind = rng.randrange(12)
    idx = [i for i, l in enumerate(lines) if l.strip() and not l.strip().startswith("#")]
    if not idx:
        return text, "empty"
    i = rng.choice(idx)
    if kind == 0:  # delete a line (a key)
        del lines[i]
        return "\n".join(lines), "delete"
    if kind == 1:  # duplicate a line (a duplicate key)
        lines.insert(i + 1, lines[i])
        return "\n".join(lines), "duplicate"
    if kind == 2:  # a key's value retyped
        m = KEY.match(lines[i])
        if m:
            lines[i] = lines[i][:m.end()] + " " + rng.choice(RETYPES)
            return "\n".join(lines), "retype"
    if kind in (3, 4, 5):  # extreme or long numbers
        nums = [(i2, m) for i2 in idx for m in NUMBER.finditer(lines[i2])]
        if nums:
            i2, m = rng.choice(nums)
            value = long_number(rng) if kind == 5 else rng.choice(EXTREMES)
            lines[i2] = lines[i2][:m.start()] + value + lines[i2][m.end():]
            return "\n".join(lines), "number"
    if kind == 6:  # a YAML bomb, under a key the parser reads or not
        b = bomb(rng.choice([4, 6, 9]), rng.choice([9, 10]))
        if is_sweep and rng.random() < 0.5:
            target = ["axes:", "  - name: bomb", "    path: duration", "    values: *a%d" % (len(b) - 1)]
            text2 = "\n".join(l for l in lines if not l.startswith("axes:"))
            return "\n".join(b) + "\n" + text2 + "\n" + "\n".join(target), "bomb"
        return "\n".join(b) + "\n" + text, "bomb"
    if kind == 7:  # garbage bytes
        data = bytearray(text.encode())
        for _ in range(rng.randrange(1, 20)):
            data[rng.randrange(len(data))] = rng.randrange(256)
        return bytes(data), "garbage"
    if kind == 8:  # truncated
        return text[: rng.randrange(len(text))], "truncate"
    if kind == 9:  # deep nesting
        n = rng.choice([100, 1000, 100000])
        return text + "\nextra: " + "[" * n + "]" * n + "\n", "deep"
    if kind == 10:  # a key's value replaced by a huge list
        m = KEY.match(lines[i])
        if m:
            lines[i] = lines[i][:m.end()] + " [" + ", ".join(["1"] * rng.choice([1000, 100000])) + "]"
            return "\n".join(lines), "list"
    if kind == 11:  # swap two lines
        j = rng.choice(idx)
        lines[i], lines[j] = lines[j], lines[i]
        return "\n".join(lines), "swap"
    lines.insert(i, lines[i] + " " + rng.choice(EXTREMES))
    return "\n".join(lines), "append"


def shipped():
    worlds, sweeps = [], []
    for dirpath, _, files in os.walk(os.path.join(ROOT, "worlds")):
        for f in sorted(files):
            if f.endswith(".yaml"):
                p = os.path.join(dirpath, f)
                (sweeps if os.sep + "sweeps" + os.sep in p else worlds).append(p)
    return sorted(worlds), sorted(sweeps)


def with_absolute_base(sweep_path):
    text = open(sweep_path).read()
    def fix(m):
        return "base: " + os.path.normpath(os.path.join(os.path.dirname(sweep_path), m.group(1)))
    return re.sub(r"^base:\s*(\S+)", fix, text, flags=re.M)


def special_cases(work, rng):
    """Special files as a world, as a sweep, and as a sweep's base."""
    fifo = os.path.join(work, "fifo.yaml")
    if not os.path.exists(fifo):
        os.mkfifo(fifo)
    cases = []
    for path in ["/dev/zero", "/dev/urandom", "/dev/null", fifo, work, "/proc/self/mem", "/nonexistent.yaml"]:
        cases.append(("world", path, "special"))
        cases.append(("sweep", path, "special"))
        s = os.path.join(work, "base_%d.yaml" % len(cases))
        with open(s, "w") as f:
            f.write("base: %s\naxes: [{path: duration, values: [1, 2]}]\n" % path)
        cases.append(("sweep", s, "special-base"))
    big = os.path.join(work, "big.yaml")
    with open(big, "w") as f:
        f.write("# " + "x" * (64 << 20) + "\nduration: 1\n")
    cases.append(("world", big, "special"))
    return cases


def classify(proc_rc, out, timed_out):
    if timed_out:
        return "hang"
    if proc_rc < 0 or "Sanitizer" in out or "runtime error:" in out or proc_rc >= 128:
        return "crash"
    if "bad_alloc" in out or "out of memory" in out.lower() or "std::length_error" in out:
        return "memory"
    if proc_rc == 0:
        return "ok"
    lines = [l for l in out.strip().split("\n") if l]
    if proc_rc == 1 and len(lines) == 1 and lines[0].startswith("formation: error: "):
        return "error"
    return "unclean"


def limit_memory(mib):
    def apply():
        if mib > 0:
            resource.setrlimit(resource.RLIMIT_AS, (mib << 20, mib << 20))
    return apply


def run_one(formation, kind, path, timeout, mem_mib):
    args = [formation, "check", path] if kind == "world" else [formation, "sweep", path, "--dry-run"]
    try:
        p = subprocess.run(args, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                           timeout=timeout, preexec_fn=limit_memory(mem_mib))
        out = p.stdout.decode(errors="replace")
        return classify(p.returncode, out, False), out[-300:]
    except subprocess.TimeoutExpired as e:
        return "hang", (e.stdout or b"").decode(errors="replace")[-300:]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--count", type=int, default=5000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--formation", default=os.path.join(ROOT, "build", "cli", "formation"))
    ap.add_argument("--timeout", type=float, default=10.0)
    ap.add_argument("--memory", type=int, default=4096, help="address-space limit per check, MiB (0: none)")
    ap.add_argument("--keep", default=None, help="folder for the bad cases")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args()
    rng = random.Random(a.seed)
    worlds, sweeps = shipped()
    work = tempfile.mkdtemp(prefix="mutate_worlds_")
    try:
        cases = special_cases(work, rng)
        sources = [("world", p, open(p).read()) for p in worlds] + [("sweep", p, with_absolute_base(p)) for p in sweeps]
        n = max(0, a.count - len(cases))
        for k in range(n):
            kind, src, text = rng.choice(sources)
            body, how = mutate_text(text, rng, kind == "sweep")
            path = os.path.join(work, "m%05d_%s.yaml" % (k, how))
            with open(path, "wb") as f:
                f.write(body if isinstance(body, bytes) else body.encode("utf-8", errors="surrogateescape"))
            cases.append((kind, path, how))
        counts = {c: 0 for c in ["crash", "hang", "memory", "unclean", "error", "ok"]}
        bad = []
        with concurrent.futures.ThreadPoolExecutor(a.jobs) as pool:
            futures = {pool.submit(run_one, a.formation, kind, path, a.timeout, a.memory): (kind, path, how)
                       for kind, path, how in cases}
            for f in concurrent.futures.as_completed(futures):
                kind, path, how = futures[f]
                outcome, tail = f.result()
                counts[outcome] += 1
                if outcome in ("crash", "hang", "memory", "unclean"):
                    bad.append((outcome, kind, path, how, tail.strip().split("\n")[-1][:200]))
        if a.keep:
            os.makedirs(a.keep, exist_ok=True)
            for outcome, kind, path, how, _ in bad:
                if os.path.isfile(path) and os.path.getsize(path) < (2 << 20):
                    shutil.copy(path, os.path.join(a.keep, outcome + "_" + os.path.basename(path)))
        if not a.quiet:
            for outcome, kind, path, how, last in sorted(bad)[:60]:
                print("%-7s %-5s %-12s %s: %s" % (outcome, kind, how, os.path.basename(path), last))
        print("mutants: %d (%d worlds' and %d sweeps' sources); " % (len(cases), len(worlds), len(sweeps)) +
              ", ".join("%s %d" % (k, v) for k, v in counts.items()))
        return 1 if counts["crash"] or counts["hang"] or counts["memory"] or counts["unclean"] else 0
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
