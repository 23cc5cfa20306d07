"""Write the derived element functions the package ships for the paper's battery, and drop stale ones.

The paper's battery is what most commands run; shipping its derivation saves the symbolic work (about
10 s of sympy) on a fresh installation and makes its compiled kernels the same on every sympy version
(docs/model.md, "Generated code"). Run after any change of the model's definition
(``model/elements.py``, ``contracts.py``, ``derive.py``, ``_kernels_template.py``, ``grip.py``,
``system.py``); ``tests/unit/test_derive.py`` fails until then.

Run: python scripts/ship_generated_model.py
"""

from __future__ import annotations

from rollerbattery.model import derive


def main() -> None:
    keep = derive.write_shipped()
    for f in derive.SHIPPED_DIR.glob("rb_*.py"):
        if f != keep:
            f.unlink()
            print(f"removed stale {f.name}")
    print(f"wrote {keep}")


if __name__ == "__main__":
    main()
