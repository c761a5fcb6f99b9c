"""Tree files -> validated node descriptions -> py_trees trees.

The format is documented in ``trees/README.md``. In short::

    params: {wait_s: 1.0}                 # tree arguments ($wait_s), overridable by include/--set
    blackboard: {handover/attempts: 0}    # initial blackboard values (count as written)
    inputs: [perception/detection]        # keys written outside this tree (by a parent or the runner)
    root:
      type: sequence
      name: Main
      params: {memory: true}
      children:
        - type: WaitFor
          name: Settle
          params: {duration_s: $wait_s}
        - include: sub.yaml               # path relative to this file
          name: Grab
          params: {speed: 0.2}            # the subtree's tree arguments
          remap: {a/b: c/d}               # remap keys for every leaf inside

Pipeline: :func:`parse` reads files (includes expanded, ``$args`` substituted, errors collected),
:func:`apply_overrides` applies ``--set`` values, :mod:`h2r_bt.validation` checks everything and
reports *all* errors as ``FILE:LINE:COL: message``, :func:`build` makes the py_trees objects.
:func:`load` does the first three and raises :class:`~h2r_bt.errors.LocatedErrors`.

For running a tree use :func:`h2r_bt.executive.load_executive`.
"""

from __future__ import annotations

import difflib
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Optional

from h2r_bt import registry, structure, yamlpos
from h2r_bt.config import parse_override
from h2r_bt.errors import H2RError, LocatedError, Location, raise_if_any
from h2r_bt.yamlpos import MarkedDict, MarkedList

TOP_KEYS = ("description", "params", "blackboard", "inputs", "root")
NODE_KEYS = ("type", "name", "params", "remap", "children", "child", "condition", "doc")
INCLUDE_KEYS = ("include", "name", "params", "remap", "doc")
_ARG_REF = re.compile(r"^\$([A-Za-z_][A-Za-z0-9_]*)$")


class _Unresolved:
    """A ``$name`` that named no tree parameter (already reported)."""


UNRESOLVED = _Unresolved()


@dataclass
class NodeDesc:
    """One node of a parsed tree, with where each part came from."""

    category: str  # "composite" | "decorator" | "leaf"
    type: str
    name: str
    location: Location  # the node's mapping
    type_location: Location
    name_location: Optional[Location]  # None when the name is implicit
    params: dict = field(default_factory=dict)
    param_locations: dict = field(default_factory=dict)  # value locations
    param_key_locations: dict = field(default_factory=dict)
    remap: dict = field(default_factory=dict)  # declared key -> actual key
    remap_locations: dict = field(default_factory=dict)  # declared key -> location of the mapping
    children: list = field(default_factory=list)
    children_location: Optional[Location] = None
    declared_children: int = 0  # children written in the file (some may have failed to parse)
    unresolved: set = field(default_factory=set)  # params whose $reference failed (reported)
    condition: Optional["NodeDesc"] = None
    doc: str = ""
    included_from: Optional[str] = None  # file of the include, for display

    @property
    def spec(self):
        if self.category == "leaf":
            return registry.lookup(self.type)
        return structure.kind(self.type)

    def walk(self, path: tuple = ()):
        """Yield (path, node) for this node and all below it (conditions included)."""
        here = path + (self.name,)
        yield here, self
        if self.condition is not None:
            yield from self.condition.walk(here + ("<condition>",))
        for child in self.children:
            yield from child.walk(here)

    def to_dict(self) -> dict:
        """A plain structure for display and the tick log header."""
        out: dict = {"name": self.name, "type": self.type, "category": self.category}
        if self.params:
            out["params"] = {k: v for k, v in self.params.items()}
        if self.remap:
            out["remap"] = dict(self.remap)
        if self.condition is not None:
            out["condition"] = self.condition.to_dict()
        if self.children:
            out["children"] = [c.to_dict() for c in self.children]
        if self.included_from:
            out["include"] = self.included_from
        return out


@dataclass
class TreeDesc:
    """A parsed tree file (includes expanded)."""

    file: str
    root: Optional[NodeDesc]
    description: str = ""
    args: dict = field(default_factory=dict)
    blackboard: dict = field(default_factory=dict)  # key -> initial value
    blackboard_locations: dict = field(default_factory=dict)
    inputs: dict = field(default_factory=dict)  # key -> location
    errors: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return {
            "file": self.file,
            "description": self.description,
            "root": self.root.to_dict() if self.root else None,
        }


@dataclass
class _Arg:
    value: Any
    location: Location


class _Parser:
    def __init__(self):
        self.errors: list[LocatedError] = []

    def error(self, location: Location, message: str) -> None:
        self.errors.append(LocatedError(location, message))

    # -- files -------------------------------------------------------------------------------
    def parse_file(self, path: Path, arg_overrides: Optional[dict], stack: tuple,
                   override_location: Optional[Location] = None, tree: Optional[TreeDesc] = None):
        """Parse one file; returns (root NodeDesc or None, its TreeDesc)."""
        file = str(path)
        try:
            data = yamlpos.load(path)
        except LocatedError as exc:
            self.errors.append(exc)
            return None, None
        desc = tree or TreeDesc(file=file, root=None)
        if not isinstance(data, MarkedDict):
            loc = getattr(data, "location", Location(file))
            self.error(loc, "a tree file must be a mapping with a 'root:' node")
            return None, desc
        for key in data:
            if key not in TOP_KEYS:
                self.error(data.key_location(key), _unknown("top-level key", key, TOP_KEYS))
        if isinstance(data.get("description"), str) and tree is None:
            desc.description = data["description"]

        args = self._parse_args(data, arg_overrides or {}, override_location)
        if tree is None:
            desc.args = {k: a.value for k, a in args.items()}

        bb = data.get("blackboard")
        if bb is not None:
            if not isinstance(bb, MarkedDict):
                self.error(data.child_location("blackboard"), "'blackboard' must map keys to initial values")
            else:
                for key, value in bb.items():
                    if not isinstance(key, str) or not registry.valid_key(key):
                        self.error(bb.key_location(key), f"invalid blackboard key {key!r}")
                        continue
                    k = registry.normalise_key(key)
                    value = self._subst(value, args, bb.child_location(key))
                    if value is UNRESOLVED:
                        continue
                    desc.blackboard.setdefault(k, value)
                    desc.blackboard_locations.setdefault(k, bb.key_location(key))

        inputs = data.get("inputs")
        if inputs is not None:
            if not isinstance(inputs, MarkedList):
                self.error(data.child_location("inputs"), "'inputs' must be a list of blackboard keys")
            else:
                for i, key in enumerate(inputs):
                    if not isinstance(key, str) or not registry.valid_key(key):
                        self.error(inputs.child_location(i), f"invalid blackboard key {key!r}")
                    elif tree is None:  # an included file's inputs are for its includer to write
                        desc.inputs.setdefault(registry.normalise_key(key), inputs.child_location(i))

        if "root" not in data:
            self.error(data.location, "missing 'root:' (the tree's top node)")
            return None, desc
        root = self.parse_node(data["root"], data.child_location("root"), path, args, stack, desc)
        if tree is None:
            desc.root = root
        return root, desc

    def _parse_args(self, data: MarkedDict, overrides: dict, override_location) -> dict:
        args: dict[str, _Arg] = {}
        raw = data.get("params")
        if raw is not None:
            if not isinstance(raw, MarkedDict):
                self.error(data.child_location("params"), "'params' must map tree parameter names to defaults")
            else:
                for key, value in raw.items():
                    if not isinstance(key, str) or not re.match(r"^[A-Za-z_][A-Za-z0-9_]*$", key):
                        self.error(raw.key_location(key), f"invalid tree parameter name {key!r}")
                        continue
                    args[key] = _Arg(value, raw.child_location(key))
        for key, (value, loc, key_loc) in overrides.items():
            if key not in args:
                known = ", ".join(sorted(args)) or "none"
                where = Path(data.location.file).name
                self.error(key_loc, _unknown(f"parameter of {where}", key, args) + f" (its params: {known})")
                continue
            args[key] = _Arg(value, loc)
        return args

    def _subst(self, value: Any, args: dict, location: Location) -> Any:
        """Replace a whole-string ``$name`` by the tree argument's value."""
        if isinstance(value, str):
            m = _ARG_REF.match(value)
            if m:
                arg = args.get(m.group(1))
                if arg is None:
                    known = ", ".join(sorted(args)) or "none"
                    self.error(location, f"unknown tree parameter '${m.group(1)}' (known: {known})")
                    return UNRESOLVED
                return arg.value
        return value

    def _subst_loc(self, value: Any, args: dict, location: Location) -> Location:
        if isinstance(value, str):
            m = _ARG_REF.match(value)
            if m and m.group(1) in args:
                return args[m.group(1)].location
        return location

    # -- nodes -------------------------------------------------------------------------------
    def parse_node(self, raw: Any, location: Location, path: Path, args: dict, stack: tuple,
                   tree: TreeDesc) -> Optional[NodeDesc]:
        if not isinstance(raw, MarkedDict):
            self.error(location, "a node must be a mapping with 'type:' (or 'include:')")
            return None
        if "include" in raw:
            return self.parse_include(raw, path, args, stack, tree)
        for key in raw:
            if key not in NODE_KEYS:
                self.error(raw.key_location(key), _unknown("node key", key, NODE_KEYS))
        if "type" not in raw:
            self.error(raw.location, "node has no 'type:' (a composite, decorator or registered leaf)")
            return None
        type_name = raw["type"]
        type_loc = raw.child_location("type")
        if not isinstance(type_name, str):
            self.error(type_loc, f"node type must be a string, got {type_name!r}")
            return None

        k = structure.kind(type_name)
        if k is not None:
            category = k.category
        elif registry.lookup(type_name) is not None:
            category = "leaf"
        else:
            hint = registry.suggest(type_name, extra=structure.KINDS)
            self.error(type_loc, f"unknown node type '{type_name}'"
                       + (f" (did you mean '{hint}'?)" if hint else " (see `h2r nodes`)"))
            # still look below for more errors
            for key in ("children", "child", "condition"):
                self._parse_children_of(raw, key, path, args, stack, tree)
            return None

        name, name_loc = type_name, None
        if "name" in raw:
            name_loc = raw.child_location("name")
            n = raw["name"]
            if not isinstance(n, str) or not n.strip():
                hint = " (YAML reads yes/no/on/off as booleans: quote the name)" if isinstance(n, bool) else ""
                self.error(name_loc, f"node name must be a non-empty string, got {n!r}{hint}")
            elif "/" in n or "." in n:
                self.error(name_loc, f"node name '{n}' must not contain '/' or '.' (they separate paths)")
            else:
                name = n
        node = NodeDesc(category, type_name, name, raw.location, type_loc, name_loc,
                        doc=raw.get("doc", "") if isinstance(raw.get("doc", ""), str) else "")
        self._parse_params(raw, node, args)
        if "remap" in raw:
            if category != "leaf":
                self.error(raw.key_location("remap"), f"'remap' applies to leaves and includes, not to {type_name}")
            else:
                self._parse_remap(raw, node)

        if category == "leaf":
            for key in ("children", "child", "condition"):
                if key in raw:
                    self.error(raw.key_location(key), f"{type_name} '{name}' is a leaf and takes no '{key}'")
        elif category == "composite":
            if "child" in raw:
                self.error(raw.key_location("child"), f"{type_name} '{name}' takes 'children:' (a list), not 'child:'")
            if "condition" in raw:
                self.error(raw.key_location("condition"), f"{type_name} '{name}' takes no 'condition'")
            node.children = self._parse_children_of(raw, "children", path, args, stack, tree, node)
            node.children_location = raw.key_location("children") if "children" in raw else None
        else:
            if "child" in raw and "children" in raw:
                self.error(raw.key_location("children"), f"{type_name} '{name}': give 'child:' or 'children:', not both")
            key = "child" if "child" in raw else "children"
            node.children = self._parse_children_of(raw, key, path, args, stack, tree, node)
            node.children_location = raw.key_location(key) if key in raw else None
            if k.takes_condition:
                if "condition" not in raw:
                    self.error(raw.location, f"{type_name} '{name}' needs a 'condition:' leaf")
                else:
                    cond = self.parse_node(raw["condition"], raw.child_location("condition"), path, args, stack, tree)
                    if cond is not None and cond.category != "leaf":
                        self.error(cond.type_location, f"the condition of {type_name} '{name}' must be a leaf, not {cond.type}")
                    elif cond is not None:
                        node.condition = cond
            elif "condition" in raw:
                self.error(raw.key_location("condition"), f"{type_name} '{name}' takes no 'condition'")
        return node

    def _parse_children_of(self, raw: MarkedDict, key: str, path, args, stack, tree,
                           node: Optional[NodeDesc] = None) -> list:
        if key not in raw:
            return []
        value = raw[key]
        loc = raw.child_location(key)
        if key in ("child", "condition"):
            if node is not None:
                node.declared_children = 1
            child = self.parse_node(value, loc, path, args, stack, tree)
            return [child] if child is not None else []
        if value is None:
            return []
        if not isinstance(value, MarkedList):
            self.error(loc, "'children' must be a list of nodes")
            if node is not None:
                node.declared_children = -1  # do not also complain about the count
            return []
        if node is not None:
            node.declared_children = len(value)
        out = []
        for i, item in enumerate(value):
            node = self.parse_node(item, value.child_location(i), path, args, stack, tree)
            if node is not None:
                out.append(node)
        return out

    def _parse_params(self, raw: MarkedDict, node: NodeDesc, args: dict) -> None:
        if "params" not in raw or raw["params"] is None:
            return
        params = raw["params"]
        if not isinstance(params, MarkedDict):
            self.error(raw.child_location("params"), "'params' must be a mapping of parameter names to values")
            return
        for key, raw_value in params.items():
            vloc = params.child_location(key)
            value = self._subst(raw_value, args, vloc)
            if value is UNRESOLVED:
                node.unresolved.add(key)
                continue
            node.params[key] = value
            node.param_locations[key] = self._subst_loc(raw_value, args, vloc)
            node.param_key_locations[key] = params.key_location(key)

    def _parse_remap(self, raw: MarkedDict, node: NodeDesc) -> None:
        remap = raw["remap"]
        if not isinstance(remap, MarkedDict):
            self.error(raw.child_location("remap"), "'remap' must map declared keys to blackboard keys")
            return
        for key, value in remap.items():
            if not isinstance(key, str) or not registry.valid_key(key):
                self.error(remap.key_location(key), f"invalid blackboard key {key!r}")
            elif not isinstance(value, str) or not registry.valid_key(value):
                self.error(remap.child_location(key), f"invalid blackboard key {value!r}")
            else:
                k = registry.normalise_key(key)
                node.remap[k] = registry.normalise_key(value)
                node.remap_locations[k] = remap.key_location(key)

    def parse_include(self, raw: MarkedDict, path: Path, args: dict, stack: tuple, tree: TreeDesc):
        for key in raw:
            if key not in INCLUDE_KEYS:
                self.error(raw.key_location(key), _unknown("include key", key, INCLUDE_KEYS))
        target = raw["include"]
        tloc = raw.child_location("include")
        if not isinstance(target, str) or not target.strip():
            self.error(tloc, f"'include' must be a file path, got {target!r}")
            return None
        sub = (path.parent / target).resolve()
        if not sub.is_file():
            self.error(tloc, f"include not found: {target} (looked for {sub})")
            return None
        if sub in stack:
            chain = " -> ".join(_short(p) for p in stack[stack.index(sub):] + (sub,))
            self.error(tloc, f"include cycle: {chain}")
            return None
        overrides = {}
        if "params" in raw and raw["params"] is not None:
            params = raw["params"]
            if not isinstance(params, MarkedDict):
                self.error(raw.child_location("params"), "include 'params' must map the subtree's tree parameters to values")
            else:
                for key, value in params.items():
                    vloc = params.child_location(key)
                    value2 = self._subst(value, args, vloc)
                    if value2 is UNRESOLVED:
                        continue
                    overrides[key] = (value2, self._subst_loc(value, args, vloc), params.key_location(key))
        sub_path = Path(os.path.normpath(path.parent / target))
        root, _ = self.parse_file(sub_path, overrides, stack + (sub,), tree=tree)
        if root is None:
            return None
        root.included_from = target
        if "name" in raw:
            n = raw["name"]
            if not isinstance(n, str) or not n.strip() or "/" in n or "." in n:
                self.error(raw.child_location("name"), f"invalid node name {n!r}")
            else:
                root.name = n
                root.name_location = raw.child_location("name")
        if "remap" in raw:
            holder = NodeDesc("leaf", "include", root.name, raw.location, tloc, None)
            self._parse_remap(raw, holder)
            used: set = set()
            for _, node in root.walk():
                if node.category != "leaf":
                    continue
                spec = node.spec
                params = {**{p.name: p.default for p in spec.params if not p.required}, **node.params}
                declared = set(spec.resolve_keys(params, "reads")) | set(spec.resolve_keys(params, "writes"))
                for d in declared:
                    actual = node.remap.get(d, d)  # the leaf's own remap applies first
                    if actual in holder.remap:
                        node.remap[d] = holder.remap[actual]
                        node.remap_locations.setdefault(d, holder.remap_locations[actual])
                        used.add(actual)
            for key in holder.remap:
                if key not in used:
                    self.error(holder.remap_locations[key],
                               f"include {target}: no leaf in it reads or writes '{key}'")
        return root


def uniquify_names(node: Optional[NodeDesc]) -> None:
    """Give implicitly named siblings distinct names (``Success``, ``Success#2``, ...), so that
    every node has a unique path. Explicit duplicates are left for validation to report."""
    if node is None:
        return
    taken = {c.name for c in node.children if c.name_location is not None}
    seen: set = set()
    for c in node.children:
        if c.name_location is None:
            base, i = c.name, 1
            while c.name in taken or c.name in seen:
                i += 1
                c.name = f"{base}#{i}"
            seen.add(c.name)
        uniquify_names(c)


def _short(p: Path) -> str:
    return p.name


def _unknown(what: str, key: Any, known: Iterable[str]) -> str:
    close = difflib.get_close_matches(str(key), [str(k) for k in known], n=1, cutoff=0.6)
    return f"unknown {what} '{key}'" + (f" (did you mean '{close[0]}'?)" if close else "")


def parse(path: str | Path, args: Optional[dict] = None) -> TreeDesc:
    """Read a tree file with its includes, tree arguments set from ``args`` (name -> value).
    Errors are collected in ``TreeDesc.errors``, not raised."""
    p = Path(path)
    parser = _Parser()
    loc = Location("<--set>")
    overrides = {k: (v, loc, loc) for k, v in (args or {}).items()} or None
    _, desc = parser.parse_file(p, overrides, (p.resolve(),))
    if desc is None:
        desc = TreeDesc(file=str(p), root=None)
    desc.errors = parser.errors
    uniquify_names(desc.root)
    return desc


def apply_overrides(tree: TreeDesc, overrides: Iterable[str]) -> None:
    """Apply ``--set`` overrides: ``NODE.PATH.param=value`` (node names from the root; the root's
    own name may be left out) or ``param=value`` for a parameter of the root node. Tree arguments
    are applied by :func:`parse` (see :func:`load`). Bad paths raise :class:`H2RError`."""
    for text in overrides:
        keys, value = parse_override(text)
        loc = Location(f"<--set {text}>")
        node = tree.root
        if node is None:
            return
        names = keys[:-1]
        if names and names[0] == node.name and not any(c.name == names[0] for c in node.children):
            names = names[1:]
        walked = [node.name]
        for n in names:
            nxt = next((c for c in node.children if c.name == n), None)
            if nxt is None and node.condition is not None and node.condition.name == n:
                nxt = node.condition
            if nxt is None:
                kids = ", ".join(c.name for c in node.children) or "none"
                raise H2RError(f"--set {text}: '{'.'.join(walked)}' has no child '{n}' (children: {kids})")
            node = nxt
            walked.append(n)
        node.params[keys[-1]] = value
        node.param_locations[keys[-1]] = loc
        node.param_key_locations[keys[-1]] = loc


def split_overrides(tree_file: str | Path, overrides: Iterable[str]) -> tuple[dict, list]:
    """Separate ``--set`` values naming a tree argument (``params:`` of the file) from node paths."""
    data = None
    args, node_sets = {}, []
    for text in overrides:
        keys, value = parse_override(text)
        if len(keys) == 1:
            if data is None:
                try:
                    data = yamlpos.load(tree_file)
                except LocatedError:
                    data = {}
            params = data.get("params") if isinstance(data, dict) else None
            if isinstance(params, dict) and keys[0] in params:
                args[keys[0]] = value
                continue
        node_sets.append(text)
    return args, node_sets


def load(path: str | Path, overrides: Iterable[str] = ()) -> TreeDesc:
    """Parse, apply ``--set`` overrides and validate; raise all errors at once
    (:class:`~h2r_bt.errors.LocatedErrors`, or one :class:`~h2r_bt.errors.LocatedError`)."""
    from h2r_bt import validation

    arg_sets, node_sets = split_overrides(path, overrides)
    desc = parse(path, arg_sets)
    if desc.root is not None and not desc.errors:
        apply_overrides(desc, node_sets)
    desc.errors.extend(validation.validate(desc))
    raise_if_any(desc.errors)
    return desc


def build(tree: TreeDesc, ctx: registry.Context):
    """Make the py_trees tree for a validated :class:`TreeDesc` (see :func:`load`)."""
    return _build_node(tree.root, ctx)


def _build_node(node: NodeDesc, ctx: registry.Context):
    spec = node.spec
    params = resolved_params(node)
    if node.category == "leaf":
        style = spec.context_style
        if style == "h2r":
            b = spec.cls(node.name, params=params, ctx=ctx, keys=node.remap)
        elif style == "kwargs+remap":
            b = spec.cls(name=node.name, remap=dict(node.remap), **params)
        else:
            b = spec.cls(name=node.name, **params)
    else:
        children = [_build_node(c, ctx) for c in node.children]
        condition = _build_node(node.condition, ctx) if node.condition is not None else None
        b = structure.build(spec, node.name, children, params, ctx, condition=condition)
    b.h2r_type = node.type
    return b


def resolved_params(node: NodeDesc) -> dict:
    """The node's parameters with defaults filled and values converted (after validation)."""
    spec = node.spec
    out = {}
    for p in spec.params:
        if p.name in node.params:
            out[p.name] = p.convert(node.params[p.name])
        elif not p.required:
            out[p.name] = p.default
    return out
