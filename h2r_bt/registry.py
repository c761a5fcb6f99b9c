"""The node registry: behaviour types that tree files may name, with typed parameters.

A leaf in a tree file names a *type* (``type: WaitForObject``); the registry maps that name to a
py_trees behaviour class plus everything the validator and the docs need to know about it: its
parameters (type, default or required, doc, choices, range) and the blackboard keys it reads and
writes. ``h2r nodes`` and ``h2r schema`` are generated from here, and validation checks every leaf
against it before anything ticks.

Registering a behaviour
-----------------------
Subclass :class:`H2RBehaviour` and decorate it::

    import py_trees
    from h2r_bt.registry import H2RBehaviour, Param, register_behaviour

    @register_behaviour(
        "WaitForObject",
        doc="Succeed once perception reports a graspable object; fail after timeout_s.",
        params=[
            Param("timeout_s", float, 30.0, "give up (detection fail) after this long", range=(0, None)),
            Param("min_score", float, 0.3, "ignore weaker detections", range=(0.0, 1.0)),
        ],
        reads=["perception/detection"],
        writes=["handover/target"],
    )
    class WaitForObject(H2RBehaviour):
        def initialise(self):
            self.started = self.now()                     # the injected clock, never wall time

        def update(self):
            det = self.read("perception/detection")     # None when the key is not set
            if det is not None and det.score >= self.p.min_score:
                self.write("handover/target", det)
                return py_trees.common.Status.SUCCESS
            if self.now() - self.started > self.p.timeout_s:
                self.feedback_message = "no object (detection fail)"
                return py_trees.common.Status.FAILURE
            return py_trees.common.Status.RUNNING

What a behaviour gets
---------------------
The loader constructs every registered leaf as ``cls(name, params=..., ctx=..., keys=...)``:

- ``self.p`` — the validated parameters as attributes (``self.p.timeout_s``); ``self.params`` is
  the same as a dict. Defaults are filled in; types are already checked (an ``int`` is accepted
  for a ``float`` parameter and converted).
- ``self.ctx`` — the :class:`Context`: ``clock`` (a :class:`~h2r_bt.ports.Clock`; sim time in
  simulation), ``robot`` / ``camera`` (ports, or None when the tree runs without them, e.g. in
  ``h2r validate``), ``config`` (a dict of loaded config files by name, e.g.
  ``ctx.config["robot"]``) and ``services`` (a dict for anything else the runner provides, e.g.
  the perception store, a controller). Behaviours must not rely on ``robot``/``camera`` in
  ``__init__``: construct cheaply, touch hardware in ``initialise``/``update``.
- ``self.read(key)`` / ``self.write(key, value)`` — blackboard access by the *declared* key name.
  The tree file may remap a key (``remap: {perception/detection: perception/left/detection}``);
  the behaviour keeps using the declared name and the loader routes it. Reading a key that is not
  set returns ``default`` (None). Access goes through a py_trees blackboard client, so the
  py_trees activity stream and access checks see it. Only declared keys can be read or written.

Keys may depend on a parameter: write ``"{key}"`` in ``reads``/``writes`` and the key is the value
of the parameter ``key`` (the built-in ``SetBlackboard`` does this).

Keys written outside the tree
-----------------------------
Keys that the executive itself writes (the per-tick perception snapshot, robot state, ...) are
declared with :func:`provide_keys` so that validation does not report them as "read but never
written"::

    from h2r_bt.registry import provide_keys
    provide_keys(["perception/detection", "robot/state"], provider="runner",
                 doc="written by the per-tick gatherer before the tree ticks")

Other py_trees classes
----------------------
A class that does not subclass :class:`H2RBehaviour` is constructed as ``cls(name=name,
remap={declared: actual}, **params)`` when its ``__init__`` takes ``remap``, else as
``cls(name=name, **params)`` (no remapping then). It gets its context through py_trees'
``setup(**kwargs)``: whatever the runner passes to :meth:`h2r_bt.executive.Executive.setup`
(e.g. ``exe.setup(context=my_context)``) reaches every node's ``setup``.

Declarations as class attributes
--------------------------------
Instead of the decorator's arguments any registered class (an :class:`H2RBehaviour` or not) may
declare ``PARAMS = {name: (type, default, doc)}`` (default None: required), ``READS`` and
``WRITES`` and register with just ``@register_behaviour("Name")``; the doc is then the first
paragraph of the class docstring.

Discovery
---------
On the first lookup the registry imports :mod:`h2r_bt.leaves` (generic built-ins) and, if it
exists, the package ``h2r_bt.behaviours`` (the handover behaviours). Import errors in either are
not hidden.
"""

from __future__ import annotations

import difflib
import importlib
import importlib.util
import inspect
import re
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any, Callable, Iterable, Mapping, Optional, Sequence

import py_trees

from h2r_bt.ports import Clock


class _Required:
    """Marker for a parameter without a default."""

    def __repr__(self) -> str:
        return "REQUIRED"


REQUIRED: Any = _Required()

# The parameter types tree files can express (YAML scalars and containers).
_TYPE_NAMES = {
    float: "float", int: "int", str: "str", bool: "bool", list: "list", dict: "dict", object: "any",
}
_KEY_TEMPLATE = re.compile(r"^\{([A-Za-z_][A-Za-z0-9_]*)\}$")
_KEY_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*$")


@dataclass(frozen=True)
class Param:
    """One documented parameter of a node type.

    ``type`` is one of ``float``, ``int``, ``str``, ``bool``, ``list``, ``dict`` or ``object``
    (any YAML value). ``default`` is
    :data:`REQUIRED` when the tree must give it. ``choices`` restricts the value to a set;
    ``range`` is ``(low, high)`` inclusive, either end ``None`` for unbounded. ``nullable`` allows
    ``null`` (YAML ``~``) as a value.
    """

    name: str
    type: type
    default: Any = REQUIRED
    doc: str = ""
    choices: Optional[Sequence[Any]] = None
    range: Optional[tuple] = None
    nullable: bool = False

    def __post_init__(self):
        if self.type not in _TYPE_NAMES:
            raise TypeError(f"Param {self.name}: unsupported type {self.type!r}")
        if self.default is not REQUIRED and not (self.default is None and self.nullable):
            problem = self.check(self.default)
            if problem:
                raise TypeError(f"Param {self.name}: default {self.default!r}: {problem}")

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    @property
    def type_name(self) -> str:
        return _TYPE_NAMES[self.type]

    def check(self, value: Any) -> Optional[str]:
        """Return a problem description, or None when ``value`` is acceptable."""
        if value is None and self.nullable:
            return None
        if not type_matches(value, self.type):
            return f"expected {self.type_name}, got {_type_of(value)} {value!r}"
        if self.choices is not None and value not in self.choices:
            close = difflib.get_close_matches(str(value), [str(c) for c in self.choices], n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            return f"must be one of {', '.join(map(str, self.choices))}{hint}"
        if self.range is not None:
            low, high = self.range
            if (low is not None and value < low) or (high is not None and value > high):
                lo = "-inf" if low is None else low
                hi = "inf" if high is None else high
                return f"{value!r} is outside [{lo}, {hi}]"
        return None

    def convert(self, value: Any) -> Any:
        """Normalise an accepted value (an int given for a float parameter becomes a float)."""
        if self.type is float and isinstance(value, int) and not isinstance(value, bool):
            return float(value)
        return value

    def to_json(self) -> dict:
        out = {"name": self.name, "type": self.type_name, "required": self.required, "doc": self.doc}
        if not self.required:
            out["default"] = self.default
        if self.choices is not None:
            out["choices"] = list(self.choices)
        if self.range is not None:
            out["range"] = list(self.range)
        if self.nullable:
            out["nullable"] = True
        return out


def type_matches(value: Any, typ: type) -> bool:
    """YAML-aware type check: bools are not ints, ints are acceptable floats."""
    if typ is object:
        return True
    if isinstance(value, bool):
        return typ is bool
    if typ is float:
        return isinstance(value, (int, float))
    return isinstance(value, typ)


def _type_of(value: Any) -> str:
    if value is None:
        return "null"
    return _TYPE_NAMES.get(type(value), type(value).__name__)


@dataclass
class Context:
    """Runtime context handed to every :class:`H2RBehaviour` (see the module docstring).

    ``clock`` is required; the rest is optional so a tree can be built for validation, display
    or unit tests without a robot.
    """

    clock: Clock
    robot: Any = None
    camera: Any = None
    config: dict = field(default_factory=dict)
    services: dict = field(default_factory=dict)
    # The clock's reading when the executive began the current tick (None between ticks): every
    # behaviour of one tick decides at this one time, however long the tick itself takes.
    tick_time: Optional[float] = None

    def now(self) -> float:
        """The time behaviours decide at: the tick's (``tick_time``) during a tick, else the clock's."""
        return float(self.clock.now() if self.tick_time is None else self.tick_time)


@dataclass(frozen=True)
class NodeSpec:
    """A registered node type: what the loader builds and the validator checks."""

    type_name: str
    cls: type
    params: tuple
    reads: tuple
    writes: tuple
    doc: str
    module: str

    @property
    def context_style(self) -> str:
        """How the loader constructs it: "h2r" (``cls(name, params=, ctx=, keys=)``),
        "kwargs+remap" (``cls(name=, remap=, **params)``) or "kwargs" (``cls(name=, **params)``)."""
        if issubclass(self.cls, H2RBehaviour):
            return "h2r"
        return "kwargs+remap" if _accepts_remap(self.cls) else "kwargs"

    def param(self, name: str) -> Optional[Param]:
        for p in self.params:
            if p.name == name:
                return p
        return None

    def resolve_keys(self, params: Mapping[str, Any], which: str) -> list:
        """Declared keys of ``which`` ('reads' or 'writes') with ``{param}`` templates filled."""
        out = []
        for key in getattr(self, which):
            m = _KEY_TEMPLATE.match(key)
            if m:
                value = params.get(m.group(1))
                if isinstance(value, str) and value:
                    out.append(normalise_key(value))
            else:
                out.append(key)
        return out

    def to_json(self) -> dict:
        return {
            "type": self.type_name,
            "doc": self.doc,
            "module": self.module,
            "class": self.cls.__name__,
            "params": [p.to_json() for p in self.params],
            "reads": list(self.reads),
            "writes": list(self.writes),
        }


@dataclass(frozen=True)
class ProvidedKey:
    key: str
    provider: str
    doc: str


_NODES: dict[str, NodeSpec] = {}
_PROVIDED: dict[str, ProvidedKey] = {}
_discovered = False


def normalise_key(key: str) -> str:
    """Blackboard keys are written without the leading '/': ``perception/detection``."""
    return key.strip().lstrip("/")


def valid_key(key: str) -> bool:
    return bool(_KEY_RE.match(normalise_key(key)))


def _check_key_decl(type_name: str, key: str, params: Sequence[Param]) -> str:
    m = _KEY_TEMPLATE.match(key)
    if m:
        p = next((p for p in params if p.name == m.group(1)), None)
        if p is None or p.type is not str:
            raise TypeError(f"{type_name}: key template {key} needs a str parameter '{m.group(1)}'")
        return key
    if not valid_key(key):
        raise TypeError(f"{type_name}: invalid blackboard key {key!r}")
    return normalise_key(key)


def _accepts_remap(cls: type) -> bool:
    try:
        return "remap" in inspect.signature(cls.__init__).parameters
    except (TypeError, ValueError):
        return False


def _params_from_class(type_name: str, cls: type) -> tuple:
    """``PARAMS = {name: (type, default, doc)}`` (default None: required) -> Params."""
    out = []
    for pname, entry in getattr(cls, "PARAMS", {}).items():
        if not isinstance(entry, tuple) or len(entry) not in (2, 3):
            raise TypeError(f"{type_name}: PARAMS['{pname}'] must be (type, default, doc)")
        typ, default = entry[0], entry[1]
        pdoc = entry[2] if len(entry) == 3 else ""
        out.append(Param(pname, typ, REQUIRED if default is None else default, pdoc))
    return tuple(out)


def register_behaviour(
    type_name: str,
    params: Optional[Iterable[Param]] = None,
    reads: Optional[Iterable[str]] = None,
    writes: Optional[Iterable[str]] = None,
    doc: Optional[str] = None,
) -> Callable[[type], type]:
    """Class decorator: make ``cls`` available to tree files as ``type: <type_name>``.

    ``params``/``reads``/``writes`` left out are taken from the class attributes ``PARAMS``
    (``{name: (type, default, doc)}``, default None meaning required), ``READS`` and ``WRITES``
    when the class has them, so a class that already declares these registers with just
    ``@register_behaviour("Name")``.

    Registering the same name twice from different classes is an error (two engineers picked
    the same name); re-registering the same class (module reload) replaces it.
    """
    if not re.match(r"^[A-Za-z_][A-Za-z0-9_]*$", type_name):
        raise TypeError(f"invalid node type name {type_name!r}")
    if type_name in RESERVED_TYPES:
        raise TypeError(f"{type_name}: the name is reserved for a composite or decorator")

    def decorate(cls: type) -> type:
        if not (isinstance(cls, type) and issubclass(cls, py_trees.behaviour.Behaviour)):
            raise TypeError(f"{type_name}: {cls!r} is not a py_trees Behaviour class")
        ps = tuple(params) if params is not None else _params_from_class(type_name, cls)
        names = [p.name for p in ps]
        if len(set(names)) != len(names):
            raise TypeError(f"{type_name}: duplicate parameter names {names}")
        rs = reads if reads is not None else getattr(cls, "READS", ())
        ws = writes if writes is not None else getattr(cls, "WRITES", ())
        reads_t = tuple(_check_key_decl(type_name, k, ps) for k in rs)
        writes_t = tuple(_check_key_decl(type_name, k, ps) for k in ws)
        old = _NODES.get(type_name)
        if old is not None and (old.module, old.cls.__qualname__) != (cls.__module__, cls.__qualname__):
            raise TypeError(
                f"node type {type_name} registered twice: {old.module}.{old.cls.__qualname__} "
                f"and {cls.__module__}.{cls.__qualname__}"
            )
        text = doc if doc is not None else (cls.__doc__ or "").strip().split("\n\n")[0]
        _NODES[type_name] = NodeSpec(
            type_name, cls, ps, reads_t, writes_t, " ".join(text.split()), cls.__module__
        )
        cls.node_type = type_name
        return cls

    return decorate


def unregister(type_name: str) -> None:
    """Remove a type (for tests that register throwaway behaviours)."""
    _NODES.pop(type_name, None)


def provide_keys(keys: Iterable[str], provider: str, doc: str = "") -> None:
    """Declare blackboard keys written by the executive/environment rather than by a node."""
    for key in keys:
        if not valid_key(key):
            raise TypeError(f"invalid blackboard key {key!r}")
        k = normalise_key(key)
        _PROVIDED[k] = ProvidedKey(k, provider, doc)


def withdraw_keys(keys: Iterable[str]) -> None:
    """Undo :func:`provide_keys` (for tests)."""
    for key in keys:
        _PROVIDED.pop(normalise_key(key), None)


def provided_keys() -> dict[str, ProvidedKey]:
    discover()
    return dict(_PROVIDED)


def discover() -> None:
    """Import the modules that register node types (once). Errors propagate."""
    global _discovered
    if _discovered:
        return
    _discovered = True
    try:
        importlib.import_module("h2r_bt.leaves")
        if importlib.util.find_spec("h2r_bt.behaviours") is not None:
            importlib.import_module("h2r_bt.behaviours")
    except BaseException:
        _discovered = False
        raise


def lookup(type_name: str) -> Optional[NodeSpec]:
    """The spec registered under ``type_name``, or None."""
    discover()
    return _NODES.get(type_name)


def suggest(type_name: str, extra: Iterable[str] = ()) -> Optional[str]:
    """The closest known type name (for 'did you mean')."""
    discover()
    candidates = list(_NODES) + list(extra)
    lowered = {c.lower(): c for c in candidates}
    if type_name.lower() in lowered:
        return lowered[type_name.lower()]
    close = difflib.get_close_matches(type_name, candidates, n=1, cutoff=0.6)
    return close[0] if close else None


def all_nodes() -> dict[str, NodeSpec]:
    discover()
    return dict(sorted(_NODES.items()))


# Composite and decorator names used by tree files (see h2r_bt.loader); leaves may not use them.
RESERVED_TYPES = frozenset(
    {
        "sequence", "selector", "parallel",
        "timeout", "retry", "repeat", "inverter", "eternal_guard", "one_shot",
        "success_is_failure", "failure_is_success", "success_is_running", "failure_is_running",
        "running_is_success", "running_is_failure", "status_map", "include",
    }
)


class H2RBehaviour(py_trees.behaviour.Behaviour):
    """Base class for registered leaves: parameters, context and remappable blackboard keys.

    Subclasses implement the usual py_trees methods (``initialise``, ``update``, ``terminate``)
    and use ``self.p``, ``self.ctx``, ``self.now()``, ``self.read``/``self.write``. ``terminate`` may be called
    more than once (nested parallels, shutdown): keep it idempotent.
    """

    node_type: str = ""

    def __init__(
        self,
        name: str,
        params: Optional[Mapping[str, Any]] = None,
        ctx: Optional[Context] = None,
        keys: Optional[Mapping[str, str]] = None,
    ):
        super().__init__(name=name)
        spec = _NODES.get(self.node_type)
        self.params = dict(params or {})
        if spec is not None:  # fill defaults so direct construction in tests works too
            for p in spec.params:
                if p.name not in self.params and not p.required:
                    self.params[p.name] = p.default
        self.p = SimpleNamespace(**self.params)
        if ctx is None:
            from h2r_bt.clock import WallClock

            ctx = Context(clock=WallClock())
        self.ctx = ctx
        # declared key -> actual blackboard key (after remapping)
        declared_reads = spec.resolve_keys(self.params, "reads") if spec else []
        declared_writes = spec.resolve_keys(self.params, "writes") if spec else []
        keys = {normalise_key(k): normalise_key(v) for k, v in (keys or {}).items()}
        self.keys = {k: keys.get(k, k) for k in declared_reads + declared_writes}
        self._readable = set(declared_reads) | set(declared_writes)
        self._writable = set(declared_writes)
        self.blackboard = self.attach_blackboard_client(name=name)
        for k in declared_reads:
            self.blackboard.register_key("/" + self.keys[k], access=py_trees.common.Access.READ)
        for k in declared_writes:  # a writer may also read back what it wrote
            self.blackboard.register_key("/" + self.keys[k], access=py_trees.common.Access.READ)
            self.blackboard.register_key("/" + self.keys[k], access=py_trees.common.Access.WRITE)

    def now(self) -> float:
        """The time this tick decides at (:attr:`Context.tick_time`): a slow behaviour early in a
        tick (a reach rollout) does not age what the later ones judge. Outside the executive's
        ticks, the clock itself."""
        return self.ctx.now()

    def key(self, declared: str) -> str:
        """The actual blackboard key for a declared one (after remapping)."""
        return self.keys[normalise_key(declared)]

    def read(self, declared: str, default: Any = None) -> Any:
        k = normalise_key(declared)
        if k not in self._readable:
            raise KeyError(f"{self.node_type} '{self.name}' did not declare reading '{k}'")
        actual = "/" + self.keys[k]
        if not self.blackboard.exists(actual):
            return default
        return self.blackboard.get(actual)

    def write(self, declared: str, value: Any) -> None:
        k = normalise_key(declared)
        if k not in self._writable:
            raise KeyError(f"{self.node_type} '{self.name}' did not declare writing '{k}'")
        self.blackboard.set("/" + self.keys[k], value, overwrite=True)
