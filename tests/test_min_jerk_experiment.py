import json


from experiments import min_jerk


def test_min_jerk_experiment_writes_table_and_figure(tmp_path):
    out = tmp_path / "mj"
    assert min_jerk.main(["--out", str(out)]) == 0
    res = json.loads((out / "table1.json").read_text())
    assert res["n_kernels"] == [5, 10, 20, 40]
    for plus, dmp in zip(res["dmpplus_mse"], res["dmp_mse"]):
        assert plus < dmp
    assert (out / "fig3.png").stat().st_size > 10_000
    assert "paper DMP+" in (out / "table1.md").read_text()


def test_min_jerk_refuses_non_empty_out(tmp_path, capsys):
    (tmp_path / "keep.txt").write_text("x")
    assert min_jerk.main(["--out", str(tmp_path)]) == 2
    assert "not empty" in capsys.readouterr().err
