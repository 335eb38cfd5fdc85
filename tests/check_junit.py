#!/usr/bin/env python3
"""What ran: reads ctest's JUnit files (ctest --output-junit) and fails unless every registered
test ran and passed.

Usage: check_junit.py --registered N [--min M] JUNIT.xml [JUNIT.xml ...]
  --registered N  number of tests ctest has registered for this selection (ctest -N): every one
                  of them must appear in the JUnit files with status "run"
  --min M         the suite's declared minimum (tests/MIN_TEST_COUNT): fewer tests ran -> fail
Exit status 0 when all ran and passed, 1 otherwise (a skip, SKIP_RETURN_CODE / GTEST_SKIP /
missing executable, counts as not run), 2 on bad usage or an unreadable file.
"""
import argparse
import sys
import xml.etree.ElementTree as ET


def main():
    ap = argparse.ArgumentParser(add_help=True)
    ap.add_argument("--registered", type=int, required=True)
    ap.add_argument("--min", type=int, default=0)
    ap.add_argument("files", nargs="+")
    try:
        args = ap.parse_args()
    except SystemExit as e:
        return 2 if e.code else 0
    passed, failed, notrun = [], [], []
    for path in args.files:
        try:
            root = ET.parse(path).getroot()
        except (OSError, ET.ParseError) as e:
            print(f"check_junit: cannot read {path}: {e}", file=sys.stderr)
            return 2
        for tc in root.iter("testcase"):
            name = tc.get("name", "?")
            status = tc.get("status", "")
            if status == "run" and tc.find("failure") is None and tc.find("skipped") is None:
                passed.append(name)
            elif status == "fail" or tc.find("failure") is not None:
                failed.append(name)
            else:  # notrun (skipped, not found), disabled, anything else
                sk = tc.find("skipped")
                why = sk.get("message", "") if sk is not None else status
                notrun.append(f"{name} ({why})")
    seen = len(passed) + len(failed) + len(notrun)
    ran = len(passed) + len(failed)
    print(f"check_junit: {seen} tests reported of {args.registered} registered: {len(passed)} passed, "
          f"{len(failed)} failed, {len(notrun)} skipped or not run; "
          + (f"declared minimum {args.min}" if args.min > 0 else "no minimum checked (a selection)"))
    ok = True
    for n in failed:
        print(f"check_junit: FAILED {n}")
        ok = False
    for n in notrun:
        print(f"check_junit: NOT RUN {n}")
        ok = False
    if seen != args.registered:
        print(f"check_junit: {args.registered - seen} registered tests are missing from the reports")
        ok = False
    if ran < args.min:
        print(f"check_junit: only {ran} tests ran, fewer than the declared minimum {args.min} "
              "(tests/MIN_TEST_COUNT)")
        ok = False
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
