"""Plain-text tables for the terminal, in the spirit of the paper's printed tables."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["heading", "table"]


def heading(text: str) -> str:
    return f"\n{text}\n{'-' * len(text)}"


def table(df: pd.DataFrame, digits: int = 3, index: bool = True) -> str:
    """Fixed-point text table with ``digits`` decimals."""
    return df.to_string(float_format=lambda v: f"{v:.{digits}f}", index=index)
