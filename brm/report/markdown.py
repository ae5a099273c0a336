"""Small writers shared by the report's sections: Markdown pipe tables, the CSV format of
every report table, and small counts in words."""

from pathlib import Path

import numpy as np
import pandas as pd

_WORDS = ("no", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten")


def md_table(df: pd.DataFrame, floatfmt: str = ".4g") -> str:
    """A pipe table (no extra dependency) with numbers formatted by ``floatfmt``, NaN empty."""
    def cell(v):
        if isinstance(v, (float, np.floating)):
            return "" if np.isnan(v) else format(v, floatfmt)
        return str(v)
    head = "| " + " | ".join(map(str, df.columns)) + " |"
    sep = "|" + "|".join("---" for _ in df.columns) + "|"
    body = ["| " + " | ".join(cell(v) for v in row) + " |" for row in df.itertuples(index=False)]
    return "\n".join([head, sep, *body])


def write_table_csv(df: pd.DataFrame, path: Path) -> None:
    """The report's CSV format: no index, ``%.10g`` floats, '\\n' line ends."""
    df.to_csv(path, index=False, float_format="%.10g", lineterminator="\n")


def count_words(n: int) -> str:
    """``n`` in words up to ten ("three"), digits above."""
    return _WORDS[n] if 0 <= n < len(_WORDS) else str(n)
