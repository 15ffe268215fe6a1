"""What the distributed tests share: checks that count failures, byte
comparison, and the verdict."""
import sys

failures = []


def expect(condition, what):
    print(("ok    " if condition else "FAIL  ") + what)
    if not condition:
        failures.append(what)


def same(a, b):
    with open(a, "rb") as fa, open(b, "rb") as fb:
        return fa.read() == fb.read()


def verdict():
    if failures:
        print(f"{len(failures)} FAILED")
        sys.exit(1)
    print("all passed")
