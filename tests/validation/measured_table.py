#!/usr/bin/env python3
"""The measured values of the validation tests as docs/validation.md's table.

Reads the XML of a validation_tests run (every test that records a
property: its name, its parameter and the properties it recorded) and prints
the Markdown table.
Usage: build/tests/validation/validation_tests --gtest_output=xml:v.xml
       python3 tests/validation/measured_table.py v.xml
"""
import sys
import xml.etree.ElementTree as ET


def main(path):
    root = ET.parse(path).getroot()
    tests = int(root.get("tests"))
    failures = int(root.get("failures")) + int(root.get("errors", "0"))
    print(f"validation_tests: {tests} tests, {failures} failed, {float(root.get('time')):.0f} s wall")
    print()
    print("| test | parameters | measured |")
    print("|---|---|---|")
    for case in root.iter("testcase"):
        props = case.find("properties")
        if props is None:
            continue
        measured = ", ".join(f"{p.get('name')} {p.get('value')}" for p in props.iter("property"))
        name = f"{case.get('classname')}.{case.get('name')}"
        print(f"| {name} | {case.get('value_param', '')} | {measured} |")


if __name__ == "__main__":
    main(sys.argv[1])
