#!/usr/bin/env python3
"""Break one formula at a time and check that the test suite notices.

Each mutant (scripts/mutants/*.py, one module per area of the method) changes one term of the
method: a wrong factor, sign, lever arm, power of a unit or vector lane. For each, a copy of the
source tree is patched and rebuilt, and the tests run against it: first the tests the mutant names
as its expected killers (to save time), then, if those pass, every C++ test (ctest) and every Python
test (pytest -x) on every platform, with no filter. A mutant must make one of them fail.

    .venv/bin/python scripts/check_mutants.py                       # all mutants
    .venv/bin/python scripts/check_mutants.py --only "Guo"          # names starting so
    .venv/bin/python scripts/check_mutants.py --table results/mutants.md

Run it with the Python of a set-up checkout (bash scripts/run_tests.sh makes .venv). --scratch
keeps the patched copy and its build between runs (the first build takes a few minutes).
"""

import argparse
import importlib
import json
import os
import pkgutil
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "scripts"))


def load_mutants():
    """{name: {"why", "edits": [(file, original, mutated)], "first": [test ids], "area"}} from scripts/mutants."""
    import mutants
    found = {}
    for info in pkgutil.iter_modules(mutants.__path__):
        module = importlib.import_module("mutants." + info.name)
        for name, mutant in module.MUTANTS.items():
            if name in found:
                sys.exit(f"mutant '{name}' is defined twice")
            found[name] = dict(mutant, area=info.name)
    return found


def run(cmd, cwd, env=None, log=None):
    result = subprocess.run(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if log:
        with open(log, "a") as f:
            f.write("$ " + " ".join(cmd) + "\n" + result.stdout)
    return result.returncode, result.stdout


def ctest_failure(output):
    for line in output.splitlines():
        if "***Failed" in line or "***Exception" in line:
            return "ctest " + line.split(":", 1)[-1].split()[0].strip()
    return "ctest"


def pytest_failure(output):
    for line in output.splitlines():
        if line.startswith("FAILED") or line.startswith("ERROR"):
            return line.split(" - ")[0].split(" ", 1)[1].replace("tests/python/", "")
    return "pytest"


def prepare(scratch, log):
    """Copy the tracked and untracked (not ignored) files to scratch/src and configure a build."""
    src, build = os.path.join(scratch, "src"), os.path.join(scratch, "build")
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=ROOT, stdout=subprocess.PIPE,
                           text=True, check=True).stdout.split()
    for f in files:
        if os.path.isfile(os.path.join(ROOT, f)):
            os.makedirs(os.path.join(src, os.path.dirname(f)), exist_ok=True)
            shutil.copy2(os.path.join(ROOT, f), os.path.join(src, f))
    if not os.path.exists(os.path.join(build, "build.ninja")):
        rc, out = run(["cmake", "-S", src, "-B", build, "-G", "Ninja", "-DCMAKE_BUILD_TYPE=Release",
                       "-DOPENMMLB_BUILD_TESTS=ON", f"-DPython3_EXECUTABLE={sys.executable}"], ROOT, log=log)
        if rc != 0:
            sys.exit("cmake failed:\n" + out)
    return src, build


def install(src, build, pkg):
    """The Python package from this build, found first on PYTHONPATH."""
    shutil.rmtree(pkg, ignore_errors=True)
    shutil.copytree(os.path.join(src, "python", "openmmlb"), os.path.join(pkg, "openmmlb"))
    for lib in ("libOpenMMLB.so", *[n for n in os.listdir(build) if n.startswith("_core")]):
        shutil.copy2(os.path.join(build, lib), os.path.join(pkg, "openmmlb", lib))
    shutil.copytree(os.path.join(build, "plugins"), os.path.join(pkg, "openmmlb", "plugins"))
    shutil.copy2(os.path.join(build, "python", "core.py"), os.path.join(pkg, "openmmlb", "core.py"))  # made by SWIG


def pytest_verdict(rc, out):
    """A failing test kills the mutant (exit code 1); any other failure of pytest (a test id that
    does not exist, no test collected) is a fault of the mutant's definition, not a kill."""
    if rc == 1:
        return pytest_failure(out)
    if rc != 0:
        sys.exit(f"pytest could not run the tests (exit code {rc}):\n{out[-2000:]}")
    return None


def ctest_verdict(rc, out):
    """A failed test program kills the mutant; ctest failing otherwise (no test matched) is a fault."""
    if rc == 0:
        return None
    if "***Failed" in out or "***Exception" in out or "***Timeout" in out:
        return ctest_failure(out)
    sys.exit(f"ctest could not run the tests (exit code {rc}):\n{out[-2000:]}")


def run_tests(src, build, env, log, first):
    """The first failing test, or None: the named tests first, then every test."""
    tests = os.path.join(src, "tests", "python")
    pytest = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider"]
    ctests = [t[len("ctest:"):] for t in first if t.startswith("ctest:")]
    pytests = [os.path.join(tests, t) for t in first if not t.startswith("ctest:")]
    if ctests:
        rc, out = run(["ctest", "--test-dir", build, "-j2", "--output-on-failure", "--no-tests=error", "-R", "|".join(ctests)],
                      ROOT, env=env, log=log)
        if ctest_verdict(rc, out):
            return ctest_verdict(rc, out)
    if pytests:
        rc, out = run(pytest + pytests, tests, env=env, log=log)
        if pytest_verdict(rc, out):
            return pytest_verdict(rc, out)
    rc, out = run(["ctest", "--test-dir", build, "-j2", "--output-on-failure"], ROOT, env=env, log=log)
    if ctest_verdict(rc, out):
        return ctest_verdict(rc, out)
    rc, out = run(pytest + [tests], tests, env=env, log=log)
    return pytest_verdict(rc, out)


def write_table(path, results, mutants):
    """The markdown table of every mutant: this run's results, with earlier runs' kept (in
    results/mutants.json, each with the commit it ran on)."""
    store = os.path.join(ROOT, "results", "mutants.json")
    known = {}
    if os.path.exists(store):
        with open(store) as f:
            known = json.load(f)
    head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, stdout=subprocess.PIPE, text=True).stdout.strip()
    known.update({name: {"killed by": caught, "tree": head} for name, caught in results})
    with open(store, "w") as f:
        json.dump(known, f, indent=1, sort_keys=True)
    lines = ["# Mutants and the tests that kill them", "",
             "Made by `scripts/check_mutants.py --table results/mutants.md`: each mutant changes one term of the method",
             "(scripts/mutants/), the tree is rebuilt and the tests run against it: first the tests the mutant names,",
             "then, if they pass, every C++ and Python test on every platform. The first failing test is named.",
             "Every mutant must be killed.", "",
             "| area | mutant | what it changes | killed by | run on |", "|---|---|---|---|---|"]
    for name, m in mutants.items():
        entry = known.get(name, {})
        caught = entry.get("killed by")
        cell = ("`" + caught + "`") if caught else ("**not killed**" if entry else "not run")
        lines.append(f"| {m['area']} | {name} | {m['why']} | {cell} | {entry.get('tree', '')} |")
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--only", nargs="*", help="names (or prefixes) of the mutants to run")
    parser.add_argument("--list", action="store_true", help="list the mutants and exit")
    parser.add_argument("--scratch", help="folder for the patched copy and its build, kept (default: a temporary one)")
    parser.add_argument("--table", help="write the result table (markdown) to this file")
    args = parser.parse_args()
    mutants = load_mutants()
    if args.list:
        for name, m in mutants.items():
            print(f"{m['area']:10s} {name:45s} {m['why']}")
        return
    names = [n for n in mutants if not args.only or any(n.startswith(o) for o in args.only)]
    if not names:
        sys.exit("no mutant matches")

    scratch = args.scratch or tempfile.mkdtemp(prefix="openmmlb-mutants-")
    os.makedirs(scratch, exist_ok=True)
    log = os.path.join(scratch, "log.txt")
    src, build = prepare(scratch, log)
    pkg = os.path.join(scratch, "pkg")
    env = dict(os.environ, PYTHONPATH=pkg, PATH=os.path.dirname(sys.executable) + os.pathsep + os.environ["PATH"])
    # Baseline: the unmutated build must pass the tests the mutants name first, or a failure
    # there would count as a kill.
    rc, out = run(["cmake", "--build", build], ROOT, env=env, log=log)
    if rc != 0:
        sys.exit("the unmutated tree does not build:\n" + out[-3000:])
    install(src, build, pkg)
    baseline = sorted({t for n in names for t in mutants[n].get("first", []) if not t.startswith("ctest:")})
    if baseline:
        tests = os.path.join(src, "tests", "python")
        rc, out = run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider"] + [os.path.join(tests, t) for t in baseline],
                      tests, env=env, log=log)
        if rc != 0:
            sys.exit("the unmutated tree fails the mutants' first tests:\n" + out[-3000:])
    results = []
    for name in names:
        mutant = mutants[name]
        originals = {}
        for path, original, mutated in mutant["edits"]:
            full = os.path.join(src, path)
            if path not in originals:
                with open(os.path.join(ROOT, path)) as f:
                    originals[path] = f.read()
            with open(full) as f:
                text = f.read()
            if text.count(original) != 1:
                sys.exit(f"mutant '{name}': the text to mutate occurs {text.count(original)} times in {path}")
            with open(full, "w") as f:
                f.write(text.replace(original, mutated))
        start = time.time()
        try:
            rc, out = run(["cmake", "--build", build], ROOT, env=env, log=log)
            if rc != 0:
                sys.exit(f"mutant '{name}' does not build:\n{out[-3000:]}")
            install(src, build, pkg)
            caught = run_tests(src, build, env, log, mutant.get("first", []))
        finally:
            for path, text in originals.items():
                with open(os.path.join(src, path), "w") as f:
                    f.write(text)
        results.append((name, caught))
        print(f"{name:45s} {'killed by ' + caught if caught else 'NOT KILLED'} ({time.time() - start:.0f} s)", flush=True)
    if args.table:
        write_table(args.table, results, mutants)
    if not args.scratch:
        shutil.rmtree(scratch, ignore_errors=True)
    sys.exit(0 if all(c for _, c in results) else 1)


if __name__ == "__main__":
    main()
