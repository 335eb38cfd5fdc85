#!/usr/bin/env python3
"""Self-test of tests/check_junit.py (what tools/test.sh trusts): synthetic ctest JUnit files in
the format ctest 3.25 writes (status="run" / "fail" / "notrun" with <skipped message=...> /
"disabled"), and the exit status each must give."""
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
CHECK = os.path.join(HERE, "check_junit.py")


def junit(cases):
    body = []
    for name, status, extra in cases:
        body.append(f'<testcase name="{name}" classname="{name}" time="0.1" status="{status}">{extra}'
                    '<system-out></system-out></testcase>')
    return ('<?xml version="1.0" encoding="UTF-8"?>\n<testsuite name="t" tests="%d">%s</testsuite>\n'
            % (len(cases), "".join(body)))


def run(cases, registered, minimum):
    with tempfile.NamedTemporaryFile("w", suffix=".xml", delete=False) as f:
        f.write(junit(cases))
        path = f.name
    try:
        r = subprocess.run([sys.executable, CHECK, "--registered", str(registered), "--min", str(minimum), path],
                           capture_output=True, text=True)
        return r.returncode, r.stdout
    finally:
        os.unlink(path)


OK = [("a", "run", ""), ("b", "run", "")]
failures = 0
for label, cases, registered, minimum, want in [
    ("all ran and passed", OK, 2, 2, 0),
    ("a SKIP_RETURN_CODE skip", OK + [("c", "notrun", '<skipped message="SKIP_RETURN_CODE=77"/>')], 3, 2, 1),
    ("a GTEST_SKIP", OK + [("c", "notrun", '<skipped message="SKIP_REGULAR_EXPRESSION_MATCHED"/>')], 3, 2, 1),
    ("a missing executable", OK + [("c", "notrun", '<skipped message="Unable to find executable"/>')], 3, 2, 1),
    ("a disabled test", OK + [("c", "disabled", "")], 3, 2, 1),
    ("a failure", OK + [("c", "fail", '<failure message=""/>')], 3, 2, 1),
    ("fewer than the declared minimum", OK, 2, 3, 1),
    ("a registered test missing from the report", OK, 3, 2, 1),
]:
    rc, out = run(cases, registered, minimum)
    ok = rc == want
    failures += not ok
    print(f"{label}: exit {rc} (want {want}) {'ok' if ok else 'FAILED'}")
    if not ok:
        print(out)
sys.exit(1 if failures else 0)
