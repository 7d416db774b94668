"""Every scenario key's unit and meaning, read off the sections' declarations (each field's ``Setting``,
``quadtrack.settings``): the JSON schema's descriptions (``quadtrack schema``, for editors), the site's table of
keys and the units in error messages all come from them, as do the defaults the table shows. A key that declares
no ``Setting`` has no row: ``declarations`` raises, so the table cannot be made and a test fails.
"""

from __future__ import annotations

import types
import typing
from typing import Any

from pydantic import BaseModel

from quadtrack.section import setting_of
from quadtrack.settings import Setting

# a unit's words, for error messages ("give metres per second, e.g. 10")
UNIT_WORDS = {
    "m": "metres",
    "m/s": "metres per second",
    "m/s^2": "metres per second squared",
    "s": "seconds",
    "deg": "degrees",
    "deg/s": "degrees per second",
    "rad": "radians",
    "rad/s": "radians per second",
    "Hz": "hertz (a whole number)",
    "N/(m/s)": "newtons per metre per second",
    "N/(m/s)^2": "newtons per (metre per second) squared",
    "steps": "control steps (a whole number)",
}


def section_of(annotation: Any) -> tuple[type[BaseModel] | None, bool]:
    """The section model inside a field's annotation (a section, an optional one, or a tuple of them), and whether
    it is a list of them."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation, False
    origin = typing.get_origin(annotation)
    args = typing.get_args(annotation)
    if origin in (typing.Union, types.UnionType):
        for a in args:
            model, listed = section_of(a)
            if model is not None:
                return model, listed
    if origin is tuple and len(args) == 2 and args[1] is Ellipsis:
        model, _ = section_of(args[0])
        return model, model is not None
    return None, False


def leaf_keys(model: type[BaseModel], prefix: str = "") -> list[str]:
    """Every key of ``model`` a scenario file can write, dotted; a section that may be left out (or a list of
    sections) is a key of its own as well as its keys' parent (``car.random``, ``car.program[].until_s``)."""
    keys = []
    for name, info in model.model_fields.items():
        sub, listed = section_of(info.annotation)
        if sub is None:
            keys.append(prefix + name)
            continue
        if listed or typing.get_origin(info.annotation) in (typing.Union, types.UnionType):
            keys.append(prefix + name)
        keys += leaf_keys(sub, f"{prefix}{name}{'[]' if listed else ''}.")
    return keys


def declarations(model: type[BaseModel]) -> dict[str, Setting]:
    """Every key of ``model`` (``leaf_keys``) with its declared ``Setting``; ``TypeError`` names a key without one."""
    found = {}
    for key in leaf_keys(model):
        setting = _setting_at(model, key.replace("[]", "").split("."))
        if setting is None:
            raise TypeError(f"scenario key {key} declares no Setting (unit and meaning)")
        found[key] = setting
    return found


def _setting_at(model: type[BaseModel], parts: list[str]) -> Setting | None:
    """The ``Setting`` of the field a key path leads to (list and tuple indices skipped), or None."""
    node: type[BaseModel] | None = model
    setting = None
    for part in parts:
        if part.isdigit():
            continue
        if node is None:  # past a value: an index into a tuple of numbers ends the path
            return setting
        info = node.model_fields.get(part)
        if info is None:
            return None
        setting = setting_of(info)
        node = section_of(info.annotation)[0]
    return setting


def unit_of(model: type[BaseModel], field: str) -> str:
    """The unit of a dotted field of ``model`` as errors name it (``car.program.2.until_s``, ``mpc.position_weight.0``):
    '' if it has none."""
    setting = _setting_at(model, field.split("."))
    return setting.unit if setting is not None else ""


def describe_schema(schema: dict[str, Any], model: type[BaseModel]) -> dict[str, Any]:
    """``model``'s JSON schema with every key's meaning and unit (``description``, ``unit``), for editors."""
    defs = schema.get("$defs", {})
    declared = declarations(model)

    def child(prop: dict[str, Any]) -> tuple[dict[str, Any] | None, bool]:
        """The section schema a property holds, and whether it holds a list of them."""
        if "$ref" in prop:
            return defs.get(prop["$ref"].rsplit("/", 1)[-1]), False
        if prop.get("type") == "array" and isinstance(prop.get("items"), dict):
            section, _ = child(prop["items"])
            return section, section is not None
        for option in prop.get("anyOf", []):
            section, listed = child(option)
            if section is not None:
                return section, listed
        return None, False

    def walk(node: dict[str, Any], prefix: str) -> None:
        for name, prop in node.get("properties", {}).items():
            key = prefix + name
            if key in declared:
                unit, meaning = declared[key].unit, declared[key].meaning
                prop["description"] = meaning.replace("`", "") + (f" ({unit})" if unit else "")
                if unit:
                    prop["unit"] = unit
            section, listed = child(prop)
            if section is not None:
                walk(section, key + ("[]." if listed else "."))

    walk(schema, "")
    return schema


def _default(model: type[BaseModel], key: str) -> str:
    """The default of a dotted key as the keys reference shows it."""
    from pydantic_core import PydanticUndefined

    node: Any = model
    info = None
    for part in key.replace("[]", "").split("."):
        info = node.model_fields[part]
        sub, _ = section_of(info.annotation)
        node = sub
    assert info is not None
    value = info.get_default(call_default_factory=True)
    if value is PydanticUndefined:
        return "required"
    if isinstance(value, dict):
        return "`{}`" if not value else f"`{value}`"
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, BaseModel):
        return ""
    if isinstance(value, tuple):
        return "`[" + ", ".join(_number(v) for v in value) + "]`"
    if isinstance(value, str):
        return f"`{value}`"
    return _number(value)


def _number(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def table(model: type[BaseModel]) -> str:
    """The site's table of scenario keys (docs/reference/scenario-keys.md): key, unit, default and meaning of each."""
    rows = ["| key | unit | default | meaning |", "| --- | --- | --- | --- |"]
    for key, setting in declarations(model).items():
        rows.append(f"| `{key}` | {setting.unit} | {_default(model, key)} | {setting.meaning} |")
    return "\n".join(rows)
