"""The operator panel in a real browser (Playwright driving Debian's chromium, headless) against the running cell
with the panel started by the launcher and an operator token set: the live view, a refused preview, Execute
refused without the token, Preview then Execute to the target (the drawing of the cell following it), Stop during a merge, and every command recorded in
the bag with its origin. Screenshots of each state are kept in the test's folder (screenshots/)."""

import http.client
import json
import os
import re
import time
from urllib.parse import urlsplit

import numpy as np
import psutil
import pytest
from playwright.sync_api import expect, sync_playwright
from rosbags.highlevel import AnyReader

from merging_bringup.demo import MISALIGNMENT_DEG, MISALIGNMENT_MM
from merging_bringup.merge_client import MergeClient
from merging_bringup.processes import System, free_ports
from merging_core.pose import Pose
from merging_core.system_model import default_model_path, load_model
from merging_ros.topics import OPERATOR_COMMANDS_TOPIC
from tests.bag_checks import assert_strict_mcap

pytestmark = pytest.mark.system

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_FLAGS = [  # a closed network: no background connections, no component updates
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
TOKEN = "operator-token-for-the-panel-test"
MERGE_TIMEOUT = 60_000  # ms


@pytest.fixture(scope="module")
def cell(tmp_path_factory):
    model = load_model(default_model_path())
    initial = Pose.from_xyz_angles(np.array(MISALIGNMENT_MM) * 1e-3, np.radians(MISALIGNMENT_DEG))
    root = tmp_path_factory.mktemp("panel")
    token_file = root / "token"
    token_file.write_text(TOKEN + "\n")
    port = free_ports(1)[0]
    system = System(
        model, str(default_model_path()), initial, root, "panel_run", root, panel_port=port, panel_token_file=token_file
    )
    system.start()
    client = MergeClient("panel_test")
    client.system, client.root, client.exit_codes = system, root, None
    try:
        client.wait_ready([p.name for p in model.positioners])
        client.wait_until(lambda: client.recorded([OPERATOR_COMMANDS_TOPIC]), 30.0, "the recorder on operator/commands")
        yield client
    finally:
        stop_cell(client)
    assert all(code == 0 for code in client.exit_codes.values()), client.exit_codes


def stop_cell(cell) -> None:
    """Close the client and stop every node (once): the bag is complete afterwards."""
    if cell.exit_codes is None:
        cell.close()
        cell.exit_codes = cell.system.stop()


@pytest.fixture(scope="module")
def page(cell):
    """The browser stands for the operator's own computer: it runs on every CPU this test was given (System.start
    moved the test off the control CPU), below the cell's real-time priorities, instead of on the one CPU that the
    planner, recorder, panel and two drivers share (~90 % busy with the cell at rest)."""
    os.sched_setaffinity(0, cell.system.caller_cpus)  # the Playwright driver starts here, the browser from it
    try:
        playwright = sync_playwright().start()
    finally:
        os.sched_setaffinity(0, cell.system.other_cpus)
    try:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_FLAGS)
        view = browser.new_page(viewport={"width": 1400, "height": 1000})
        started = time.perf_counter()
        view.goto(cell.system.panel_address, wait_until="load")
        print(f"panel page loaded in {(time.perf_counter() - started) * 1e3:.0f} ms")
        view.screenshots = cell.root / "screenshots"
        view.screenshots.mkdir()
        yield view
        browser.close()
    finally:
        playwright.stop()


def shot(page, name: str) -> None:
    page.screenshot(path=str(page.screenshots / f"{name}.png"), full_page=True)


def number(text: str, unit: str) -> float:
    return float(re.search(rf"(-?[0-9.]+) {unit}", text).group(1))


def test_the_page_shows_all_four_positioners_live(cell, page):
    for name in ("positioner_1", "positioner_2", "positioner_3", "positioner_4"):
        expect(page.locator(f"#pos-{name} .state")).to_have_text("IDLE", timeout=10_000)
    expect(page.locator("#pos-positioner_4 .margin")).to_contain_text("heartbeat margin")
    expect(page.locator("#backend")).to_have_text("backend: sim", timeout=10_000)
    expect(page.locator("#role")).to_have_text("role: viewer")
    count = int(page.locator("#live").get_attribute("data-count"))
    panel = psutil.Process(cell.system.node("panel").process.pid)
    panel.cpu_percent()
    began = time.monotonic()
    # the live view keeps updating (its rate is the benchmark's business): ten more updates, however slowly
    page.wait_for_function(f"Number(document.querySelector('#live').dataset.count) >= {count + 10}", timeout=60_000)
    elapsed = time.monotonic() - began
    print(f"live view: {10 / elapsed:.1f} updates/s; panel process {panel.cpu_percent():.1f} % of one core")
    expect(page.locator("#axis-positioner_2_z .position")).not_to_have_text("–")
    # the demo's start, 0.3 deg about x, -0.2 about y, 0.25 about z, reads as such (X,Y,Z mm, RX,RY,RZ deg)
    expect(page.locator("#part-pose")).not_to_have_text("–")
    shown = [float(v) for v in page.locator("#part-pose").inner_text().split(",")]
    np.testing.assert_allclose(shown, [*MISALIGNMENT_MM, *MISALIGNMENT_DEG], atol=0.01)
    shot(page, "live")


def test_an_out_of_stroke_target_is_refused_at_its_field_and_nothing_moves(cell, page):
    before = cell.part_pose
    page.fill("[name=target]", "900,0,0,0,0,0")
    page.click("#preview")
    expect(page.locator("#error-target")).to_contain_text("OUT_OF_STROKE", timeout=20_000)
    expect(page.locator("#execute")).to_be_disabled()
    shot(page, "refused_preview")
    page.wait_for_timeout(500)
    assert cell.part_pose.distance_to(before)[0] < 1e-6
    expect(page.locator("#pos-positioner_1 .state")).to_have_text("IDLE")


def preview(page, target: str) -> None:
    page.fill("[name=target]", target)
    page.click("#preview")
    expect(page.locator("#plan-summary")).to_contain_text("verified", timeout=20_000)
    expect(page.locator("#plot .main-svg").first).to_be_visible()
    expect(page.locator("#execute")).to_be_enabled()


def test_without_the_token_execute_is_refused_and_nothing_moves(cell, page):
    before = cell.part_pose
    preview(page, "0,0,0,0,0,0")
    page.once("dialog", lambda dialog: dialog.accept())
    page.click("#execute")
    expect(page.locator("#error-form")).to_contain_text("refused (403)", timeout=10_000)
    shot(page, "execute_refused")
    page.wait_for_timeout(1000)
    assert cell.part_pose.distance_to(before)[0] < 1e-6
    expect(page.locator("#pos-positioner_3 .state")).to_have_text("IDLE")


def test_preview_then_execute_ends_at_the_target_and_the_page_says_so(cell, page):
    page.fill("#token", TOKEN)
    expect(page.locator("#role")).to_have_text("role: operator")
    preview(page, "0,0,0,0,0,0")
    shot(page, "preview")
    drawing = page.locator("#drawing")
    for view in ("#drawing-top", "#drawing-side"):
        expect(page.locator(f"{view} .plan-path")).to_have_count(1)  # the reference point's
        expect(page.locator(f"{view} .plan-joint-path")).to_have_count(4)
        expect(page.locator(f"{view} .ball-joint")).to_have_count(4)
        expect(page.locator(f"{view} .reference")).to_have_count(1)
        expect(page.locator(f"{view} .force-arrow[data-load=normal]")).to_have_count(4)  # grey: the part at rest
    expect(page.locator("#drawing-detail .plan-path")).to_have_count(1)
    expect(page.locator("#drawing-detail .reference")).to_have_count(1)
    misaligned = drawing.screenshot()
    questions = []
    page.once("dialog", lambda dialog: (questions.append(dialog.message), dialog.accept()))
    page.click("#execute")
    expect(page.locator("#stop")).to_be_visible(timeout=10_000)
    shot(page, "executing")
    expect(page.locator("#merge-phase")).to_have_text("SUCCESSFUL", timeout=MERGE_TIMEOUT)
    assert re.search(r"Execute the merge of [0-9.]+ s to the target 0,0,0,0,0,0", questions[0]), questions
    result = page.locator("#merge-result").inner_text()
    assert number(result, "mm") <= 0.1 and number(result, "deg") <= 0.001, result
    assert cell.part_pose.distance_to(Pose.identity())[0] <= 1e-4
    expect(page.locator("#stop-banner")).to_be_hidden()
    shot(page, "merged")
    assert drawing.screenshot() != misaligned  # the drawing followed the part (ball joints 27 mm further on)
    expect(page.locator("#drawing-detail .label")).to_contain_text("x 0.00, y 0.00, z 0.00")


def test_stop_without_the_token_ends_a_merge_in_a_coordinated_stop_shown_on_the_page(cell, page):
    """Anyone who sees the page may stop the cell: the operator starts the merge, a viewer (no token) stops it."""
    page.fill("#token", TOKEN)
    preview(page, "20,-15,10,0,0,0")
    page.once("dialog", lambda dialog: dialog.accept())
    page.click("#execute")
    expect(page.locator("#pos-positioner_1 .state")).to_have_text("FOLLOWING", timeout=10_000)
    page.fill("#token", "")
    expect(page.locator("#role")).to_have_text("role: viewer", timeout=10_000)
    page.wait_for_timeout(1500)
    page.click("#stop")
    banner = page.locator("#stop-banner")
    expect(banner).to_contain_text("COORDINATED STOP", timeout=10_000)
    expect(banner).to_contain_text("operator stop from the panel")
    expect(page.locator("#merge-phase")).to_have_text("STOPPED", timeout=MERGE_TIMEOUT)
    expect(page.locator("#pos-positioner_2 .state")).to_have_text("HOLDING")
    shot(page, "stopped")


def http_request(cell, method: str, path: str, body: bytes | None = None) -> tuple[int, str]:
    """(status, body) of one raw HTTP request to the panel: the path as written, not normalised by a client."""
    address = urlsplit(cell.system.panel_address)
    connection = http.client.HTTPConnection(address.hostname, address.port, timeout=30)
    try:
        connection.request(method, path, body=body, headers={"Content-Type": "application/json"})
        response = connection.getresponse()
        return response.status, response.read().decode(errors="replace")
    finally:
        connection.close()


@pytest.mark.parametrize(
    "path, body, reason",
    [
        ("/api/preview", b"{not json", "the body is not valid JSON"),
        ("/api/preview", b"\xff\xfe", "the body is not valid JSON"),
        ("/api/preview", b"[1, 2]", "the body must be a JSON object, got list"),
        ("/api/preview", b'{"target": {"x": 1}}', "form fields ['target'] must be text or numbers"),
        ("/api/preview", b'{"targte": "0,0,0,0,0,0"}', "unknown form fields ['targte']"),
        ("/api/execute", b"", "the body is not valid JSON"),
        ("/api/execute", b'"id"', "the body must be a JSON object, got str"),
        ("/api/execute", b'{"preview_id": 5}', "preview_id must be the text of a preview's id, got 5"),
        ("/api/execute", b"{}", "preview_id must be the text of a preview's id, got None"),
    ],
)
def test_malformed_commands_are_answered_400_with_the_reason_and_nothing_moves(cell, path, body, reason):
    before = cell.part_pose
    status, text = http_request(cell, "POST", path, body)
    assert status == 400 and json.loads(text)["message"].startswith(reason), (status, text)
    assert cell.part_pose.distance_to(before)[0] < 1e-6


@pytest.mark.parametrize(
    "path",
    [
        "/nowhere",
        "/api/nothing",
        "/history/nobag/",
        "/history/../../etc/passwd",
        "/history/%2E%2E/",
        "/history/%2E%2E/token",
        "/history/panel_run/..%2F..%2Ftoken",
        "/history/panel_run/%2E%2E%2Ftoken",
        "/history/panel_run/metadata.yaml",
        "/static/../access.py",
        "/static/%2E%2E/access.py",
    ],
)
def test_unknown_paths_and_path_traversal_are_404(cell, path):
    status, text = http_request(cell, "GET", path)
    assert status == 404, (path, status, text[:200])
    assert TOKEN not in text


def test_every_command_is_recorded_with_its_origin(cell, page):
    """Last: the bag is read once the cell has stopped (the module's fixtures end with the recorder)."""
    stop_cell(cell)
    bag = cell.system.bag_directory
    assert_strict_mcap(bag)
    with AnyReader([bag]) as reader:
        connections = [c for c in reader.connections if c.topic == "/" + OPERATOR_COMMANDS_TOPIC]
        commands = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(connections=connections)]
    sent = [(c.command, c.accepted, c.origin) for c in commands]
    operator, viewer = "merging-panel client 127.0.0.1 (operator)", "merging-panel client 127.0.0.1 (viewer)"
    assert ("preview", True, viewer) in sent
    assert ("execute", False, viewer) in sent
    assert ("execute", True, operator) in sent and ("stop", True, viewer) in sent
    refused = next(c for c in commands if c.command == "preview" and c.outcome.startswith("OUT_OF_STROKE"))
    assert "target 900,0,0,0,0,0" in refused.detail
