"""The model registry names each model without importing it (start-up, issue 26), and its
names cannot drift from the models' own."""

import subprocess
import sys

from skidsteer.models import MODELS


def test_every_key_is_its_module_name():
    # imports each module: the key must be the `name` the module itself declares
    assert {k: MODELS[k].name for k in MODELS} == {k: k for k in MODELS}


def test_the_names_import_no_model_and_no_numpy():
    code = ("import sys; from skidsteer.models import MODELS; names = sorted(MODELS); "
            "print(names, 'numpy' in sys.modules, "
            "any(m.startswith('skidsteer.models.') and m != 'skidsteer.models.options' "
            "for m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split("] ")[1].split()
    assert out == ["False", "False"]
