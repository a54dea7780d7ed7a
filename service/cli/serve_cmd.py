"""``shm serve [--host 127.0.0.1] [--port 8000]``: the service on the settings of the environment."""

from __future__ import annotations

import argparse


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--host", default="127.0.0.1", help="address to listen on")
    parser.add_argument("--port", type=int, default=8000, help="TCP port")
    parser.add_argument("--json", action="store_true", help="print the URL as JSON on stdout, logs stay on stderr")


def serve(*, host: str, port: int, settings=None, announce_json: bool = False) -> int:
    import json
    import sys

    import uvicorn

    from service.api.app import create_app
    from service.logs import configure_logging
    from service.settings import Settings

    settings = settings or Settings()
    configure_logging(settings.log_level)
    url = f"http://{host}:{port}"
    if announce_json:
        print(json.dumps({"url": url, "docs": f"{url}/docs"}), flush=True)
    else:
        print(f"shm serve: {url}  (API {url}/api/v1, docs {url}/docs)", file=sys.stderr, flush=True)
    uvicorn.run(create_app(settings), host=host, port=port, log_config=None, access_log=False)
    return 0


def run(args: argparse.Namespace) -> int:
    return serve(host=args.host, port=args.port, announce_json=args.json)
