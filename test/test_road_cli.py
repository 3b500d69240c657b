"""vload-road: summary, CSV, plot, one-line errors."""
import numpy as np
import pytest

from vload_ros.cli.road import main, welch_psd
from vload_ros.core import road as R


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_csv_is_the_generated_road_and_summary_has_rms_and_iri(tmp_path, capsys):
    out = tmp_path / 'road.csv'
    code, stdout, err = run(capsys, 'iso8608:class=C,seed=1', '--length', '500', '--dx', '0.1',
                            '--csv', str(out))
    assert code == 0 and err == ''
    expected = R.iso8608('C', length=500.0, dx=0.1, seed=1)
    back = R.from_csv(out)
    np.testing.assert_allclose(back.z, expected.z, rtol=1e-9, atol=1e-15)
    assert 'length 500 m' in stdout and '5001 samples' in stdout
    rms_line = next(line for line in stdout.splitlines() if line.startswith('elevation:'))
    assert f'rms {1e3 * np.std(expected.z):.4g} mm' in rms_line
    assert 'analytic rms 15.23 mm' in stdout
    assert 'IRI (Golden Car, 80 km/h):' in stdout


def test_analytic_roads_are_sampled_and_enveloped(tmp_path, capsys):
    out = tmp_path / 'h.csv'
    code, stdout, _ = run(capsys, 'harmonic:amplitude=0.01,omega=20', '--speed', '10', '--length',
                          '100', '--dx', '0.05', '--x0', '5', '--envelope', '0.5', '--csv',
                          str(out), '--no-iri')
    assert code == 0 and 'IRI' not in stdout
    data = np.loadtxt(out, delimiter=',', skiprows=1)
    assert data[0, 0] == 5.0 and data.shape == (2001, 2)
    # Wavelength 2 pi 10 / 20 = 3.14 m; the 0.5 m sinc^2 footprint keeps 1 - 0.25 / 3.14 of it.
    wavelength = 2 * np.pi * 10.0 / 20.0
    gain = np.max(np.abs(data[500:1500, 1])) / 0.01
    assert gain == pytest.approx(1 - 0.25 / wavelength, abs=0.01)


@pytest.mark.parametrize('argv, word', [
    (['iso8608:class=X'], 'class'),
    (['bump:height=1'], "missing key 'length'"),
    (['flat', '--length', 'abc'], '--length'),
    (['flat', '--bogus'], 'unrecognized'),
    (['csv:path=/no/such/file.csv'], 'file.csv'),
    (['flat', '--csv', '/no/such/dir/out.csv', '--no-iri'], 'cannot write'),
])
def test_errors_are_one_line_without_traceback(capsys, argv, word):
    code, stdout, err = run(capsys, *argv)
    assert code != 0
    assert err.startswith('vload-road: error:') and word in err
    assert err.count('\n') == 1 and 'Traceback' not in err


def test_welch_psd_of_the_cli_is_calibrated():
    p = R.iso8608('C', length=4000.0, dx=0.05, seed=4)
    f, pxx = welch_psd(p)
    sel = (f > 0.05) & (f < 2.0)
    ratio = np.mean(pxx[sel] / p.source.psd(f[sel]))
    assert ratio == pytest.approx(1.0, abs=0.1)


def test_plot_is_a_png(tmp_path, capsys):
    pytest.importorskip('matplotlib')
    out = tmp_path / 'road.png'
    code, stdout, err = run(capsys, 'iso8608:class=B,seed=2 + bump:height=0.05,length=2,at=100',
                            '--length', '300', '--plot', str(out), '--no-iri')
    assert code == 0, err
    assert out.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
