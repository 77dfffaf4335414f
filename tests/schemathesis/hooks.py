"""Schemathesis hooks for the OpenAPI conformance test (tests/tests/openapi.rs).

One check of our own: a request the schema allows may be refused with 422 only with a
code the operation documents as a refusal (its `x-mst-refusals`, also listed in its
description) — for what a schema cannot express, such as a character no font covers
or an image with no object. schemathesis.toml lets positive_data_acceptance pass 422
for that reason, so this check is what keeps the allowance to exactly those codes.
"""

import itertools
import os
import re
import threading
import urllib.error
import urllib.request

import schemathesis

_log_lock = threading.Lock()


def _record(line):
    """Appends a line to $MST_HOOK_LOG, which the Rust test reads to see the check ran."""
    path = os.environ.get("MST_HOOK_LOG")
    if path:
        with _log_lock, open(path, "a", encoding="utf-8") as f:
            f.write(line + "\n")


@schemathesis.check
def refusals_are_documented(ctx, response, case):
    """A schema-valid request refused with 422 carries one of the operation's documented refusal codes."""
    meta = case.meta
    if meta is None or not meta.generation.mode.is_positive or response.status_code != 422:
        return None
    listed = case.operation.definition.raw.get("x-mst-refusals", [])
    try:
        code = response.json()["error"]["code"]
    except Exception:  # not the API's error body: response_schema_conformance reports that
        code = None
    _record(f"{'ok' if code in listed else 'refused'} {case.method} {case.operation.path} {code}")
    if code not in listed:
        raise AssertionError(
            f"A schema-valid request was refused with 422 `{code}`, which is not among this "
            f"operation's documented refusals ({', '.join(listed) or 'none'})."
        )
    return None


_serial = itertools.count()
_KEY = re.compile(r"^[!-~]{1,200}$")


@schemathesis.hook
def before_call(context, case, kwargs):
    """Two adjustments to what is sent, neither making a request more or less valid.

    Submissions: a schema-valid one's Idempotency-Key is made unique (a suffix), so
    schema-valid jobs reach validation instead of mostly replaying the first key
    (409); idempotency has its own end-to-end test.

    Event streams stay open while their job runs, and schemathesis reads a response
    whole: a job's stream is asked for once the job is finished (cancelled here, so it
    ends with its terminal event). Jobs of this run only; the ids come from its answers.
    """
    if case.operation.path == "/v1/jobs" and case.method.upper() == "POST":
        if case.meta is None or not case.meta.generation.mode.is_positive:
            return  # a negative case is sent exactly as generated
        headers = case.headers or {}
        for name in list(headers):
            if name.lower() == "idempotency-key" and _KEY.match(str(headers[name])):
                headers[name] = f"{str(headers[name])[:180]}~{next(_serial)}"
        return
    if case.operation.path != "/v1/jobs/{id}/events":
        return
    job = str((case.path_parameters or {}).get("id", ""))
    if not job.isalnum():
        return
    request = urllib.request.Request(
        f"{os.environ['MST_URL']}/v1/jobs/{job}/cancel",
        method="POST",
        headers={"Authorization": f"Bearer {os.environ['MST_KEY']}", "Content-Length": "0"},
    )
    try:
        urllib.request.urlopen(request, timeout=10).read()
    except urllib.error.HTTPError:
        pass  # not a job (404), already finished (409), not an id (400): nothing to end
