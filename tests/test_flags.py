"""hertz_head_drop/flags.py: the one table from API keywords to command-line options (rule 5)."""
from __future__ import annotations

from hertz_head_drop.flags import OPTIONS, for_command_line


def test_a_free_standing_keyword_becomes_its_option():
    assert for_command_line("pass mass_kg=2.159 (kg)") == "pass --mass 2.159 (kg)"
    assert for_command_line("pass allow_high=True to run it anyway") == "pass --allow-high to run it anyway"
    assert for_command_line("give body=NAME or geom=NAME") == "give --body NAME or --geom NAME"
    assert for_command_line("heights_m=0.15,0.3 and height_m=0.3") == "--heights 0.15,0.3 and --height 0.3"


def test_python_the_user_types_is_left_alone():
    text = "Fix: use EngineSettings(timestep_s=1e-4) or hhd.export(..., force=True); obj.mass_kg=1"
    assert for_command_line(text) == text
    assert for_command_line("no keyword here: mass 2 kg, --mass 2") == "no keyword here: mass 2 kg, --mass 2"


def test_every_option_is_a_flag_and_every_keyword_an_identifier():
    assert all(k.isidentifier() and v.startswith("--") and " " not in v for k, v in OPTIONS.items())
    assert len(set(OPTIONS.values())) == len(OPTIONS)


def test_a_keyword_named_without_a_value_is_the_option_alone():
    assert for_command_line("give subject=... (neonate, 5mo)") == "give --subject (neonate, 5mo)"
    assert for_command_line("check_model: whole_model=True: the root body") == "check_model: --whole-model: the root body"
    assert for_command_line("(duration_s=S simulates longer)") == "(--duration S simulates longer)"


def test_a_bracketed_remark_or_a_list_is_text_but_a_call_is_python():
    assert for_command_line("a sphere (geom=NAME picks one)") == "a sphere (--geom NAME picks one)"
    assert for_command_line("scenarios=... grades your own fall, isolated_only=True the head alone") == \
        "--scenario grades your own fall, --isolated-only the head alone"
    assert for_command_line("hhd.export(scene, out_dir=d, force=True) (or force=True)") == \
        "hhd.export(scene, out_dir=d, force=True) (or --force)"
    assert for_command_line("f(g(x), mass_kg=2)") == "f(g(x), mass_kg=2)"
