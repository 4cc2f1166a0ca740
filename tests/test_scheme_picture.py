"""A catalog scheme's picture, as a notebook cell shows it and as the report copies it."""

from __future__ import annotations

import pytest

from drake_robctl.schemes.catalog import SCHEMES, UnknownSchemeError
from drake_robctl.schemes.picture import scheme_picture, write_scheme_pictures

NAME = "inverse_dynamics_controller"


def _leaf_names(diagram):
    return {s.get_name() for s in diagram.GetSystems()}


def test_picture_is_the_svg_of_the_built_scheme():
    pic = scheme_picture(NAME)
    svg = pic._repr_svg_()
    assert svg.lstrip().startswith("<?xml") and "<svg" in svg
    names = _leaf_names(SCHEMES.get(NAME).build().diagram)
    assert names and all(n in svg for n in names), "a block of the scheme is missing"
    assert pic.figure == SCHEMES.get(NAME).figure and NAME in repr(pic)


def test_pictures_in_a_folder_are_kept_unless_overwritten(tmp_path):
    paths = write_scheme_pictures(tmp_path, [NAME, NAME])
    assert list(paths) == [NAME] and paths[NAME].read_text().count("<svg") == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"{NAME}.svg"]  # no INDEX.md, no temp
    paths[NAME].write_text("stale")
    write_scheme_pictures(tmp_path, [NAME])
    assert paths[NAME].read_text() == "stale"
    write_scheme_pictures(tmp_path, [NAME], overwrite=True)
    assert "<svg" in paths[NAME].read_text()
    with pytest.raises(UnknownSchemeError, match="pd_gravity_linear"):
        write_scheme_pictures(tmp_path, ["no_such_scheme"])
