"""The panel's web side (aiohttp) on its own thread and asyncio loop: one page and its local assets (Plotly from the
plotly package: nothing comes from the internet), the live state as JSON, the commands, and the bags' reports.

Routes: GET / (the page), /static/*, /api/state, /api/history, /history/<bag>/ (its report.md rendered) and
/history/<bag>/<file> (its plots); POST /api/preview (the form), /api/execute ({preview_id}), /api/stop.
Commands carry the operator token in the X-Operator-Token header when the panel has one."""

from __future__ import annotations

import asyncio
import json
import threading
from pathlib import Path

import markdown
import plotly
from aiohttp import web

from merging_interfaces.msg import OperatorCommand

from .access import TOKEN_HEADER
from .plan_form import FORM_FIELDS, FormError, parse_form

STATIC = Path(__file__).parent / "static"
PLOTLY_JS = Path(plotly.__file__).parent / "package_data" / "plotly.min.js"
START_TIMEOUT = 10.0  # s for the server to bind its port


def bad_request(reason: str) -> web.HTTPBadRequest:
    """400 with a JSON body that says why, as every answer of the panel's API has."""
    return web.HTTPBadRequest(text=json.dumps({"message": reason}), content_type="application/json")


async def json_object(request: web.Request) -> dict:
    """The request's body as a JSON object; 400 naming the problem when it is not valid JSON or not an object."""
    try:
        body = await request.json()
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise bad_request(f"the body is not valid JSON ({error})") from None
    if not isinstance(body, dict):
        raise bad_request(f"the body must be a JSON object, got {type(body).__name__}")
    return body


def origin_of(request: web.Request, role: str) -> str:
    """The sender as recorded: the panel, the client's address and its role (operator or viewer)."""
    return f"merging-panel client {request.remote} ({role})"


class WebServer:
    """Serves the panel of node (a PanelNode) on host:port from a thread of its own."""

    def __init__(self, node, host: str, port: int):
        self.node, self.host, self.port = node, host, port
        self.loop = asyncio.new_event_loop()
        self.thread = threading.Thread(target=self._run, name="panel_web")
        self.ready = threading.Event()
        self.error: BaseException | None = None
        self.runner: web.AppRunner | None = None

    @property
    def address(self) -> str:
        return f"http://{self.host}:{self.port}/"

    def start(self) -> None:
        """Bind and serve; raises what binding raised (e.g. the port in use)."""
        self.thread.start()
        if not self.ready.wait(START_TIMEOUT):
            raise TimeoutError(f"the panel did not start serving on {self.address} within {START_TIMEOUT:.0f} s")
        if self.error is not None:
            raise self.error

    def stop(self) -> None:
        if self.thread.is_alive():
            asyncio.run_coroutine_threadsafe(self._shutdown(), self.loop).result(10.0)
            self.loop.call_soon_threadsafe(self.loop.stop)
            self.thread.join(10.0)

    def _run(self) -> None:
        asyncio.set_event_loop(self.loop)
        try:
            self.loop.run_until_complete(self._serve())
        except BaseException as error:  # reported to start()
            self.error = error
            self.ready.set()
            return
        self.ready.set()
        self.loop.run_forever()
        self.loop.close()

    async def _serve(self) -> None:
        app = web.Application()
        app.add_routes(
            [
                web.get("/", self._page),
                web.get("/static/plotly.min.js", self._plotly),
                web.static("/static", STATIC),
                web.get("/api/state", self._state),
                web.get("/api/history", self._history),
                web.get("/history/{bag}/", self._report),
                web.get("/history/{bag}/{file}", self._bag_file),
                web.post("/api/preview", self._preview),
                web.post("/api/execute", self._execute),
                web.post("/api/stop", self._stop),
            ]
        )
        self.runner = web.AppRunner(app, access_log=None)
        await self.runner.setup()
        await web.TCPSite(self.runner, self.host, self.port).start()

    async def _shutdown(self) -> None:
        if self.runner is not None:
            await self.runner.cleanup()

    @staticmethod
    def _token(request: web.Request) -> str | None:
        return request.headers.get(TOKEN_HEADER)

    async def _page(self, request: web.Request) -> web.FileResponse:
        return web.FileResponse(STATIC / "index.html")

    async def _plotly(self, request: web.Request) -> web.FileResponse:
        return web.FileResponse(PLOTLY_JS, headers={"Cache-Control": "max-age=86400"})

    async def _state(self, request: web.Request) -> web.Response:
        return web.json_response(self.node.snapshot(self._token(request)))

    async def _history(self, request: web.Request) -> web.Response:
        return web.json_response(self.node.history())

    def _bag(self, request: web.Request) -> Path:
        bag = self.node.bag_root / request.match_info["bag"]
        if bag.parent != self.node.bag_root or not (bag / "metadata.yaml").exists():
            raise web.HTTPNotFound(text=f"no recorded bag {request.match_info['bag']!r}")
        return bag

    async def _report(self, request: web.Request) -> web.Response:
        report = self._bag(request) / "report.md"
        if not report.exists():
            raise web.HTTPNotFound(text=f"no report for {report.parent.name} (merging-report writes it)")
        body = markdown.markdown(report.read_text(), extensions=["tables"])
        page = (
            f"<!doctype html><html><head><meta charset='utf-8'><title>{report.parent.name}</title>"
            "<link rel='stylesheet' href='/static/panel.css'></head><body class='report'>"
            f"<p><a href='/'>&larr; panel</a></p>{body}</body></html>"
        )
        return web.Response(text=page, content_type="text/html")

    async def _bag_file(self, request: web.Request) -> web.FileResponse:
        bag = self._bag(request)
        path = bag / request.match_info["file"]
        if path.parent != bag or path.suffix not in (".png", ".md") or not path.exists():
            raise web.HTTPNotFound(text=f"no file {request.match_info['file']!r} in {bag.name}")
        return web.FileResponse(path)

    async def _preview(self, request: web.Request) -> web.Response:
        fields = await json_object(request)
        unknown = sorted(set(fields) - set(FORM_FIELDS))
        if unknown:
            raise bad_request(f"unknown form fields {unknown}; the form has {list(FORM_FIELDS)}")
        not_text = sorted(name for name, value in fields.items() if not isinstance(value, str | int | float))
        if not_text:
            raise bad_request(f"form fields {not_text} must be text or numbers")
        origin = origin_of(request, self.node.access.role(self._token(request)))
        try:
            form = parse_form(fields)
        except FormError as error:
            self.node.record(origin, OperatorCommand.PREVIEW, str(fields), False, error.message)
            return web.json_response(
                {"success": False, "error_code": "INVALID_INPUT", "message": error.message, "field": error.field}
            )
        return web.json_response(await self.node.preview(form, origin))

    async def _execute(self, request: web.Request) -> web.Response:
        preview_id = (await json_object(request)).get("preview_id")
        if not isinstance(preview_id, str):
            raise bad_request(f"preview_id must be the text of a preview's id, got {preview_id!r}")
        token = self._token(request)
        origin = origin_of(request, self.node.access.role(token))
        status, answer = await self.node.execute(preview_id, origin, token)
        return web.json_response(answer, status=status)

    async def _stop(self, request: web.Request) -> web.Response:
        status, answer = self.node.stop_motion(origin_of(request, self.node.access.role(self._token(request))))
        return web.json_response(answer, status=status)
