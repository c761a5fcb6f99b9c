"""``h2r schema``: JSON Schema for tree files, generated from the registry."""

from __future__ import annotations

import json
from pathlib import Path

from h2r_bt.schema import tree_schema

NAME = "schema"
HELP = "print the JSON Schema of tree files (generated from the registered node types)"


def add_arguments(parser) -> None:
    parser.add_argument("-o", "--output", metavar="FILE", help="write to FILE instead of stdout")


def main(args) -> int:
    text = json.dumps(tree_schema(), indent=2, default=str)
    if args.output:
        Path(args.output).write_text(text + "\n", encoding="utf-8")
        print(args.output)
    else:
        print(text)
    return 0
