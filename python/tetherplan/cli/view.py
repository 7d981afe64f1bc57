"""`tetherplan view`: a result in 3-D in the browser (viser), or as one HTML page."""

from __future__ import annotations

from pathlib import Path

from ..errors import TaskError
from ..io.result import read_result
from ..view import viewer
from ..view.frames import view_data


def run(args) -> int:
    result = read_result(args.result)
    data = view_data(result, source=str(args.result))
    try:
        if args.html:
            Path(args.html).parent.mkdir(parents=True, exist_ok=True)
            shown = viewer.save_page(data, args.html)
            print(f"{args.result}: {len(shown)} of {data.states} states in {args.html} (opens offline in a browser)")
            return 0
        viewer.serve(data, port=args.port, host=args.host)
    except ImportError as exc:
        raise TaskError(f"view needs viser: pip install 'tetherplan[view]' ({exc})") from exc
    return 0


def add_parser(commands) -> None:
    view = commands.add_parser(
        "view", help="look at a result in 3-D in the browser",
        description="Serve RESULT as an interactive 3-D scene (viser): the robot, tool, slider, table, "
                    "obstacles, goals as frames and each state's cable coloured by A_cc (green 0, red at the "
                    "task's threshold), with a state slider, a play button and the A_cc curve. With --html, "
                    "write one self-contained page instead, which plays the states back and needs no network. "
                    "Needs the [view] extra.")
    view.add_argument("result", help="result file (JSON)")
    view.add_argument("--html", help="write a self-contained HTML page here instead of serving")
    view.add_argument("--port", type=int, default=8080, help="port to serve on (default 8080)")
    view.add_argument("--host", default="127.0.0.1", help="address to serve on (default 127.0.0.1; 0.0.0.0 for "
                                                        "other machines)")
    view.set_defaults(run=run, output_files=lambda a: [(a.html, "--html")])
