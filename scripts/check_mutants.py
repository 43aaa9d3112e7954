#!/usr/bin/env python3
"""Break one formula at a time and check that the test suite notices.

Each mutant scales one term of the method by a few per cent: the moving-wall term of eq. 13 at
walls and at spheres, Guo's forcing prefactor, the quadratic part of the equilibrium (eq. 8). For
each, a copy of the source tree is patched and rebuilt, and the C++ tests (ctest) and Python tests
(pytest -x) of one platform run against it; a mutant must make one of them fail. The first failing
test is printed.

    .venv/bin/python scripts/check_mutants.py            # all mutants, about 20 minutes on 2 cores
    .venv/bin/python scripts/check_mutants.py --only "Guo prefactor"

Run it with the Python of a set-up checkout (bash scripts/run_tests.sh makes .venv).
"""

import argparse
import os
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# name: (the platform whose tests must catch it, [(file, original text, mutated text), ...]). A
# mutant of the shared code or of the Reference platform must fail a physics test on the Reference
# platform (the comparison of CPU against Reference is not run for it); a mutant of the CPU sweep,
# which computes these formulas itself, must fail the CPU platform's tests, which compare it with
# the Reference platform.
GUO_REFERENCE = ("openmmapi/src/LBFluid.cpp", "forcing = 1.0 - 0.5/params.tau;",
                 "forcing = 1.1*(1.0 - 0.5/params.tau);")
GUO_CPU = ("platforms/cpu/src/CpuLBFluid.cpp", "const double forcing = 1.0 - 0.5/this->params.tau;",
           "const double forcing = 1.1*(1.0 - 0.5/this->params.tau);")
QUADRATIC_REFERENCE = ("openmmapi/include/internal/D3Q15.h",
                       "return w[q]*(drho + rho*(3.0*cu + 4.5*cu*cu - 1.5*uu));",
                       "return w[q]*(drho + rho*(3.0*cu + 1.02*(4.5*cu*cu - 1.5*uu)));")
QUADRATIC_CPU = [("platforms/cpu/src/CpuLBFluid.cpp",  # the moving populations, then the rest population
                  "square = (Real(4.5)*cu)*cu, uu15 = Real(1.5)*uu;",
                  "square = Real(1.02)*((Real(4.5)*cu)*cu), uu15 = Real(1.02)*(Real(1.5)*uu);"),
                 ("platforms/cpu/src/CpuLBFluid.cpp",
                  "eq0 = w0*(drho - rho*(Real(1.5)*uu));",
                  "eq0 = w0*(drho - rho*(Real(1.02)*(Real(1.5)*uu)));")]
MUTANTS = {
    "wall moving-wall term x0.9": ("Reference", [("openmmapi/src/LBFluid.cpp",
                                                  "link.shift = 6.0*lattice::w[q]*lattice::cdot(q, U);",
                                                  "link.shift = 0.9*6.0*lattice::w[q]*lattice::cdot(q, U);")]),
    "sphere moving-wall term x0.9": ("Reference", [("openmmapi/include/internal/D3Q15.h",
                                                    "return gPost - 6.0*w[q]*cU;",
                                                    "return gPost - 0.9*6.0*w[q]*cU;")]),
    "Guo prefactor x1.1 (Reference)": ("Reference", [GUO_REFERENCE]),
    "Guo prefactor x1.1 (CPU)": ("CPU", [GUO_CPU]),
    "quadratic term x1.02 (Reference)": ("Reference", [QUADRATIC_REFERENCE]),
    "quadratic term x1.02 (CPU)": ("CPU", QUADRATIC_CPU),
}


def run(cmd, cwd, env=None, log=None):
    result = subprocess.run(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if log:
        with open(log, "a") as f:
            f.write(result.stdout)
    return result.returncode, result.stdout


def first_failure(output, marker):
    lines = [l for l in output.splitlines() if marker in l]
    return lines[0].strip() if lines else output.strip().splitlines()[-1] if output.strip() else "?"


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--only", nargs="*", help="names (or prefixes) of the mutants to run")
    parser.add_argument("--keep", action="store_true", help="keep the scratch folder")
    args = parser.parse_args()
    names = [n for n in MUTANTS if not args.only or any(n.startswith(o) for o in args.only)]

    scratch = tempfile.mkdtemp(prefix="openmmlb-mutants-")
    src, build, pkg = (os.path.join(scratch, d) for d in ("src", "build", "pkg"))
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=ROOT, stdout=subprocess.PIPE,
                           text=True, check=True).stdout.split()
    for f in files:
        if os.path.isfile(os.path.join(ROOT, f)):
            os.makedirs(os.path.join(src, os.path.dirname(f)), exist_ok=True)
            shutil.copy2(os.path.join(ROOT, f), os.path.join(src, f))
    log = os.path.join(scratch, "log.txt")
    rc, out = run(["cmake", "-S", src, "-B", build, "-G", "Ninja", "-DCMAKE_BUILD_TYPE=Release",
                   "-DOPENMMLB_BUILD_TESTS=ON", f"-DPython3_EXECUTABLE={sys.executable}"], ROOT, log=log)
    if rc != 0:
        sys.exit("cmake failed:\n" + out)
    env = dict(os.environ, PYTHONPATH=pkg, PATH=os.path.dirname(sys.executable) + os.pathsep + os.environ["PATH"])
    results = []
    for name in names:
        platform, edits = MUTANTS[name]
        originals = {}
        for path, original, mutated in edits:
            if path not in originals:
                with open(os.path.join(ROOT, path)) as f:
                    originals[path] = f.read()
            with open(os.path.join(src, path)) as f:
                text = f.read()
            if text.count(original) != 1:
                sys.exit(f"mutant '{name}': the text to mutate occurs {text.count(original)} times in {path}")
            with open(os.path.join(src, path), "w") as f:
                f.write(text.replace(original, mutated))
        rc, out = run(["cmake", "--build", build], ROOT, env=env, log=log)
        if rc != 0:
            sys.exit(f"mutant '{name}' does not build:\n{out[-3000:]}")
        # the Python package from this build, found first on PYTHONPATH
        shutil.rmtree(pkg, ignore_errors=True)
        shutil.copytree(os.path.join(src, "python", "openmmlb"), os.path.join(pkg, "openmmlb"))
        for lib in ("libOpenMMLB.so", *[n for n in os.listdir(build) if n.startswith("_core")]):
            shutil.copy2(os.path.join(build, lib), os.path.join(pkg, "openmmlb", lib))
        shutil.copytree(os.path.join(build, "plugins"), os.path.join(pkg, "openmmlb", "plugins"))
        shutil.copy2(os.path.join(build, "python", "core.py"), os.path.join(pkg, "openmmlb", "core.py"))  # made by SWIG
        ctest_names = {"Reference": "TestReference", "CPU": "TestCpu"}[platform]
        rc, out = run(["ctest", "--test-dir", build, "-j2", "--output-on-failure", "-R", ctest_names, "--no-tests=error"],
                      ROOT, env=env, log=log)
        if rc != 0:
            caught = "ctest: " + first_failure(out, "***Failed").split()[-4] + ", " + first_failure(out, "exception:")
        else:
            rc, out = run([sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "-k", platform,
                           os.path.join(src, "tests", "python")], os.path.join(src, "tests", "python"), env=env, log=log)
            caught = ("pytest: " + first_failure(out, "FAILED")) if rc != 0 else None
        for path, text in originals.items():
            with open(os.path.join(src, path), "w") as f:
                f.write(text)
        results.append((name, caught))
        print(f"{name:34s} {'caught by ' + caught if caught else 'NOT CAUGHT'}", flush=True)
    if not args.keep:
        shutil.rmtree(scratch, ignore_errors=True)
    else:
        print("scratch:", scratch)
    sys.exit(0 if all(c for _, c in results) else 1)


if __name__ == "__main__":
    main()
