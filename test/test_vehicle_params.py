"""Vehicle parameters: presets, overrides, validation messages naming field and unit."""
import math

import pytest

from vload_ros.core.models import build_model
from vload_ros.core.vehicles import (DEFAULT_PRESET, DYNAMIC_KINDS, load_presets, make_params,
                                     vehicle_params)


def test_every_preset_builds_a_finite_model_with_source():
    presets = load_presets()
    for name in ('paper_1dof', 'paper_qcm', 'paper_hcm2', 'paper_hcm4', 'golden_car',
                 'truck_2axle'):
        assert name in presets
    for name, entry in presets.items():
        assert entry['source'].strip()
        model = build_model(entry['model'], vehicle_params(entry['model'], name))
        assert model.weight > 0
        static = build_model('static', vehicle_params('static', name))
        assert static.wheel_names == model.wheel_names


def test_paper_table_1_values():
    p = vehicle_params('hcm4')
    assert (p.m_s, p.J, p.l1, p.l2, p.m_1, p.m_2, p.k_1) == (1200, 2100, 0.847, 1.513, 62.2, 60,
                                                             134000)
    q = vehicle_params('qcm')
    assert (q.m_s, q.c_s, q.k_s, q.m_u, q.c_u, q.k_u) == (241.5, 300, 6000, 41.5, 1500, 140000)
    assert vehicle_params('1dof').k_s == 12394
    assert vehicle_params('hcm2').k_r == 21000
    assert set(DEFAULT_PRESET) == {'static', *DYNAMIC_KINDS}


def test_overrides_apply_and_are_validated():
    p = vehicle_params('qcm', None, {'m_s': 300})
    assert p.m_s == 300.0 and p.k_u == 140000.0
    with pytest.raises(ValueError, match=r'm_s .*kg'):
        vehicle_params('qcm', None, {'m_s': -1})
    with pytest.raises(ValueError, match=r'k_u .*N/m'):
        vehicle_params('qcm', None, {'k_u': 0})
    with pytest.raises(ValueError, match=r"unknown qcm parameter 'k_x'"):
        vehicle_params('qcm', None, {'k_x': 1})
    with pytest.raises(ValueError, match=r'c_s .*finite'):
        vehicle_params('qcm', None, {'c_s': math.nan})
    with pytest.raises(ValueError, match=r'l1 \+ l2 \(wheelbase, m\)'):
        vehicle_params('hcm2', None, {'l1': 0.0, 'l2': 0.0})
    with pytest.raises(ValueError, match='must be a number'):
        vehicle_params('hcm4', None, {'J': 'heavy'})


def test_preset_model_mismatch_and_unknown_names():
    with pytest.raises(ValueError, match='is a qcm vehicle'):
        vehicle_params('hcm4', 'paper_qcm')
    with pytest.raises(ValueError, match="unknown vehicle preset 'nope'"):
        vehicle_params('qcm', 'nope')
    with pytest.raises(ValueError, match='model must be one of'):
        vehicle_params('hcm3')
    assert vehicle_params('static', 'golden_car').m_u == 37.5


def test_vehicle_from_yaml_file(tmp_path):
    f = tmp_path / 'mycar.yaml'
    f.write_text('mycar:\n  model: qcm\n  source: test\n  params: {m_s: 250, c_s: 1000, '
                 'k_s: 16000, m_u: 40, c_u: 0, k_u: 150000}\n')
    assert vehicle_params('qcm', str(f)).k_s == 16000
    assert vehicle_params('qcm', f'{f}:mycar').m_u == 40
    with pytest.raises(ValueError, match='no preset'):
        vehicle_params('qcm', f'{f}:other')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('mycar: [1, 2\n')
    with pytest.raises(ValueError, match='not valid YAML'):
        vehicle_params('qcm', str(bad))
    with pytest.raises(ValueError, match='cannot read'):
        vehicle_params('qcm', str(tmp_path / 'missing.yaml'))
    incomplete = tmp_path / 'inc.yaml'
    incomplete.write_text('c:\n  model: qcm\n  params: {m_s: 250}\n')
    with pytest.raises(ValueError, match=r'c_s .* is missing'):
        vehicle_params('qcm', str(incomplete))


def test_make_params_rejects_huge_values():
    with pytest.raises(ValueError, match=r'k_s .*<= 1e\+10 N/m'):
        make_params('1dof', {'m_s': 1, 'c_s': 1, 'k_s': 1e300})
