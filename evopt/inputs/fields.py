"""The typed numbers and the section base of the problem-file schema (shared by its modules)."""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field
from pydantic_core import PydanticUndefined

# strict: an int is accepted for a float, a bool or a numeric string is not
Positive = Annotated[float, Field(gt=0, strict=True, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, strict=True, allow_inf_nan=False)]
Fraction = Annotated[float, Field(gt=0, le=1, strict=True, allow_inf_nan=False)]
Unit = Annotated[float, Field(ge=0, le=1, strict=True, allow_inf_nan=False)]
Text = Annotated[str, Field(min_length=1, strict=True)]


def doc(unit: str, text: str, default: Any = PydanticUndefined, **limits):
    """A key's documentation: its unit (``-`` for none) and meaning (the problem-file reference
    in docs/ and ``evopt keys`` are generated from these), and physically grounded ``limits``
    (``le=``, ``lt=``) beyond which the physics would overflow or the input is surely a mistake."""
    return Field(default, description=text, json_schema_extra={"unit": unit}, **limits)


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)
