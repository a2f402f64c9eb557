"""A pydantic validation error as the one line a user reads: ``file: key (line L): message``.

The location is the dotted key in the YAML (union tags dropped), with its line from the
:class:`~riskroute.config.yamlload.YamlDocument` or the ``--set`` string that set it; the
message says what is wrong in the config's words (``must be > 0 (got -3)``, ``unknown key
'massk_kg' (did you mean 'mass_kg'?)``).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Annotated, Any, get_args, get_origin

from pydantic import BaseModel, ValidationError

from riskroute.config.limits import PLAUSIBLE, must_be, typo_hint
from riskroute.config.sections import Config, member_types, section_model
from riskroute.config.yamlload import YamlDocument, YamlPath, dotted
from riskroute.errors import InputError


def show(value: Any) -> str:
    """A short, YAML-looking rendering of a value for messages."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return repr(value if len(value) <= 60 else value[:57] + "...")
    if isinstance(value, float):
        if math.isnan(value):
            return ".nan"
        if math.isinf(value):
            return ".inf" if value > 0 else "-.inf"
        return repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, dict):
        return "a mapping" if value else "an empty mapping"
    if isinstance(value, (list, tuple)):
        return "a list" if value else "an empty list"
    return type(value).__name__


def _quoted_names(text: str) -> list[str]:
    return re.findall(r"'([^']*)'", str(text))


def _type_word(error_type: str) -> str | None:
    words = {
        "int_type": "an integer",
        "int_parsing": "an integer",
        "int_from_float": "an integer",
        "float_type": "a number",
        "float_parsing": "a number",
        "string_type": "text",
        "bool_type": "true or false",
        "bool_parsing": "true or false",
        "list_type": "a list",
        "tuple_type": "a list",
        "dict_type": "a mapping of keys to values",
        "model_type": "a mapping of keys to values",
        "model_attributes_type": "a mapping of keys to values",
    }
    return words.get(error_type)


def _message(error: Mapping[str, Any], model_at_parent: type[BaseModel] | None) -> str:
    """A human message for one pydantic error (without the location)."""
    kind = error["type"]
    ctx = error.get("ctx") or {}
    got = error.get("input")
    bounds = {
        "greater_than": ">",
        "greater_than_equal": ">=",
        "less_than": "<",
        "less_than_equal": "<=",
    }
    if kind in bounds:
        bound = next(iter(ctx.values()))
        hint = ""
        plausible = PLAUSIBLE.get(dotted(_walk_loc(tuple(error["loc"]))[0]))
        upper = kind in ("less_than", "less_than_equal")
        if plausible is not None and upper and isinstance(got, (int, float)):
            typo = typo_hint(float(got), plausible.limit) if plausible.exponent_typo else ""
            hint = typo or f"; {plausible.why}"
        return must_be(bounds[kind], bound, show(got), hint)
    if kind == "finite_number":
        return f"must be a finite number (got {show(got)})"
    if kind == "missing":
        return "required"
    if kind == "extra_forbidden":
        key = str(error["loc"][-1])
        known = list(model_at_parent.model_fields) if model_at_parent is not None else []
        hint = suggest(key, known)
        if key == "variance":
            hint = " (give the standard deviation as std: std = sqrt(variance))"
        variant = ""
        for tag_key in ("model", "mode"):
            if model_at_parent is not None and tag_key in model_at_parent.model_fields:
                tags = get_args(model_at_parent.model_fields[tag_key].annotation)
                if len(tags) == 1:
                    variant = f" for {tag_key} {tags[0]!r}"
        return f"unknown key {key!r}{variant}{hint}"
    if kind == "literal_error":
        return (
            f"must be one of: {', '.join(_quoted_names(ctx.get('expected', '')))} (got {show(got)})"
        )
    if kind == "union_tag_invalid":
        expected = ", ".join(_quoted_names(ctx.get("expected_tags", "")))
        return f"must be one of: {expected} (got {show(ctx.get('tag'))})"
    if kind == "union_tag_not_found":
        tag = "".join(_quoted_names(ctx.get("discriminator", ""))) or "model"
        return f"required (the {tag} decides which other keys apply)"
    if kind == "string_too_short":
        return "must not be empty"
    if kind == "too_short":
        return f"must list at least {ctx.get('min_length', 1)} item(s)"
    if kind == "too_long":
        return f"must list at most {ctx.get('max_length')} item(s)"
    if kind == "config_rule":
        return str(error["msg"])
    if kind == "value_error":
        return str(error["msg"]).removeprefix("Value error, ")
    word = _type_word(kind)
    if word is not None:
        return f"must be {word} (got {show(got)})"
    return f"{error['msg']} (got {show(got)})"


def _item_discriminator(annotation: Any) -> str | None:
    """The discriminator of an ``Annotated[Union[...], Field(discriminator=...)]`` list item."""
    if get_origin(annotation) is not Annotated:
        return None
    for meta in get_args(annotation)[1:]:
        discriminator = getattr(meta, "discriminator", None)
        if isinstance(discriminator, str):
            return discriminator
    return None


def _walk_loc(loc: Sequence[str | int]) -> tuple[YamlPath, type[BaseModel] | None]:
    """Pydantic's error location → the path in the YAML (union tags dropped), model at its end.

    Pydantic puts the tag of a discriminated union into the location
    (``("wind", "observations", "fle")``); the YAML has no such level.
    """
    path: list[str | int] = []
    current: Any = Config
    tag_key: str | None = None  # the discriminator whose tag comes next in ``loc``
    for part in loc:
        members = member_types([current])
        if tag_key is not None:
            key, tag_key = tag_key, None
            variant = next(
                (
                    m
                    for m in members
                    if isinstance(m, type)
                    and issubclass(m, BaseModel)
                    and key in m.model_fields
                    and part in get_args(m.model_fields[key].annotation)
                ),
                None,
            )
            current = variant
            continue
        path.append(part)
        model = section_model(current)
        if model is not None and isinstance(part, str) and part in model.model_fields:
            field = model.model_fields[part]
            current = field.annotation
            tag_key = field.discriminator if isinstance(field.discriminator, str) else None
        elif isinstance(part, int):
            sequence = next((m for m in members if get_origin(m) in (list, tuple)), None)
            current = get_args(sequence)[0] if sequence is not None else None
            tag_key = _item_discriminator(current)
        else:
            current = None
    return tuple(path), section_model(current)


def validation_error(
    exc: ValidationError,
    document: YamlDocument,
    override_paths: Mapping[tuple[str, ...], str],
    file: str | Path,
) -> InputError:
    """The first pydantic error as a one-line InputError with the dotted key and its line."""
    errors = exc.errors(include_url=False)
    # A misspelt key usually explains a "required" error too: report it first.
    error = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
    loc = tuple(error["loc"])
    _, parent_model = _walk_loc(loc[:-1]) if error["type"] == "extra_forbidden" else (None, None)
    path, _ = _walk_loc(loc)
    ctx = error.get("ctx") or {}
    if error["type"] == "config_rule" and "field" in ctx:
        path = path + tuple(
            int(part) if part.isdigit() else part for part in str(ctx["field"]).split(".")
        )
    elif error["type"] in ("union_tag_invalid", "union_tag_not_found"):
        path = (*path, str(ctx.get("discriminator", "model")).strip("'"))
    message = _message(error, parent_model)
    others = [e for e in errors if e is not error]
    if others:
        shown = [
            f"{dotted(_walk_loc(tuple(e['loc']))[0]) or 'config'}: {_message(e, None)}"
            for e in others[:3]
        ]
        more = f"; +{len(others) - 3} more" if len(others) > 3 else ""
        message += f" (also {'; '.join(shown)}{more})"
    where = dotted(path) or "config"
    matching = [set_path for set_path in override_paths if tuple(path[: len(set_path)]) == set_path]
    override = override_paths[max(matching, key=len)] if matching else None
    if override is not None:
        where += f" (--set {override})"
    elif path in document.lines:
        where += f" (line {document.lines[path][0]})"
    return InputError(message, file=file, where=where)


def suggest(key: str, known: Sequence[str]) -> str:
    """`` (did you mean 'mass_kg'?)`` for a misspelt ``key``, else the known keys."""
    import difflib  # on use (≈ 1.5 ms): a valid config never needs it

    close = difflib.get_close_matches(key, known, n=1, cutoff=0.6)
    if close:
        return f" (did you mean {close[0]!r}?)"
    return f" (known keys: {', '.join(known)})" if known else ""
