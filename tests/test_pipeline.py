"""Tests of cfs_book.pipeline: profiles, notebook sources, toc."""
import json

import pytest
import yaml

from cfs_book import pipeline


def test_every_notebook_is_a_clean_source_with_parameters_cell():
    stems = pipeline.available_notebooks()
    assert stems
    for stem in stems:
        nb = json.loads((pipeline.NOTEBOOKS / f"{stem}.ipynb").read_text())
        code = [c for c in nb["cells"] if c["cell_type"] == "code"]
        assert not any(c.get("outputs") for c in code), f"{stem} committed with outputs"
        assert not any(c.get("execution_count") for c in code), f"{stem} committed with execution counts"
        tagged = [c for c in code if "parameters" in c.get("metadata", {}).get("tags", [])]
        assert len(tagged) == 1, f"{stem} needs exactly one cell tagged 'parameters'"
        src = "".join(tagged[0]["source"])
        assert "profile" in src and "results_dir" in src


def test_profiles_cover_every_notebook_and_name_real_parameters():
    profiles = pipeline.load_profiles()
    for stem in pipeline.available_notebooks():
        assert stem in profiles, f"profiles.yaml lacks {stem}"
        nb = json.loads((pipeline.NOTEBOOKS / f"{stem}.ipynb").read_text())
        params_src = "".join(
            "".join(c["source"]) for c in nb["cells"]
            if "parameters" in c.get("metadata", {}).get("tags", [])
        )
        for prof in pipeline.PROFILES:
            for name in profiles[stem][prof] or {}:
                assert f"{name} =" in params_src, f"{stem}: profile {prof} sets unknown parameter {name!r}"


def test_notebook_parameters_injects_profile_and_results_dir(tmp_path):
    stem = pipeline.available_notebooks()[0]
    p = pipeline.notebook_parameters(stem, "quick", tmp_path)
    assert p["profile"] == "quick" and "results_dir" in p
    with pytest.raises(ValueError, match="profile must be one of"):
        pipeline.notebook_parameters(stem, "medium", tmp_path)
    with pytest.raises(ValueError, match="no entry for notebook"):
        pipeline.notebook_parameters("99_nothing", "quick", tmp_path)


def test_profiles_file_missing_profile_is_an_error(tmp_path):
    f = tmp_path / "profiles.yaml"
    f.write_text(yaml.safe_dump({"04_lft_modification": {"quick": {}}}))
    with pytest.raises(ValueError, match="lacks profile"):
        pipeline.load_profiles(f)


def test_toc_lists_chapters_in_order(tmp_path):
    pipeline.write_toc(tmp_path, ["04_lft_modification", "05a_sdm_coupling"])
    toc = yaml.safe_load((tmp_path / "_toc.yml").read_text())
    files = [c["file"] for part in toc["parts"] for c in part["chapters"]]
    assert files == ["chapters/04_lft_modification", "chapters/05a_sdm_coupling", "scorecard", "rerun"]


def test_every_notebook_matches_its_percent_source():
    import importlib.util
    spec = importlib.util.spec_from_file_location("nbsource", pipeline.ROOT / "tools" / "nbsource.py")
    nbsource = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(nbsource)
    for stem in pipeline.available_notebooks():
        src = pipeline.NOTEBOOKS / "src" / f"{stem}.py"
        assert src.exists(), f"{stem} has no source notebooks/src/{stem}.py"
        assert (pipeline.NOTEBOOKS / f"{stem}.ipynb").read_text() == nbsource.render(stem), (
            f"notebooks/{stem}.ipynb is stale: run .venv/bin/python tools/nbsource.py {stem}")
