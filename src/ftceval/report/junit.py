"""JUnit XML for CI readers: one ``<testcase>`` per case, ``<failure>`` when the verdict
differs from ``expect`` (or matches ``--fail-on``), ``<error>`` for an invalid file. The
properties carry ``capture_steps`` as the JSON does (:mod:`.document`)."""

from __future__ import annotations

import xml.etree.ElementTree as ET

from ..assess import FileOutcome
from .document import case_bound
from .proofs import proof_text


def to_junit(outcomes: list[FileOutcome], fail_on: frozenset[str] = frozenset()) -> str:
    suites = ET.Element("testsuites", name="ftceval")
    for o in outcomes:
        suite = ET.SubElement(suites, "testsuite", name=o.file)
        tests = failures = errors = 0
        seconds = 0.0
        if not o.ok:
            tests, errors = 1, 1
            case = ET.SubElement(suite, "testcase", classname=o.file, name="load", time="0")
            error = ET.SubElement(case, "error", message="invalid scenario file")
            error.text = "\n".join(o.errors)
        for c in o.result.cases if o.result else ():
            tests += 1
            seconds += c.seconds
            case = ET.SubElement(
                suite, "testcase", classname=o.file, name=c.case, time=f"{c.seconds:.3f}"
            )
            props = ET.SubElement(case, "properties")
            bound = case_bound(c)
            for key, value in (
                ("verdict", c.verdict),
                ("lower_bound", c.capture.lower),
                ("proven_lower_bound", bound.value),
                ("lower_bound_kind", bound.kind),
                ("upper_bound", c.capture.upper),
                ("max_steps", c.max_steps),
                ("expected", c.expected),
            ):
                ET.SubElement(
                    props, "property", name=key, value="" if value is None else str(value)
                )
            message = None
            if c.as_expected is False:
                message = f"verdict {c.verdict}, expected {c.expected}"
            elif c.verdict in fail_on:
                message = f"verdict {c.verdict} (--fail-on)"
            if message:
                failures += 1
                failure = ET.SubElement(case, "failure", message=message)
                failure.text = proof_text(c.reason)
            out = ET.SubElement(case, "system-out")
            out.text = proof_text(c.reason)
        suite.set("tests", str(tests))
        suite.set("failures", str(failures))
        suite.set("errors", str(errors))
        suite.set("time", f"{seconds:.3f}")
    ET.indent(suites)
    return ET.tostring(suites, encoding="unicode", xml_declaration=True) + "\n"
