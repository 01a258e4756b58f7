import sys, yaml
sys.path.insert(0, '/work/wt/oracle/tests/oracle')
import make_suite as ms
doc = yaml.safe_load(open(ms.SEAT))
doc['parameters']['S_p_m2']['value'] = 0.0
doc['parameters']['S_p_m2']['source'] = 'control: no stabilising parachutes'
yaml.safe_dump(doc, open('/tmp/osuite/ctrl/seat_nochute.yaml', 'w'), sort_keys=False)
ms.SEAT = '/tmp/osuite/ctrl/seat_nochute.yaml'
ms.make_record('/tmp/osuite/ctrl', 'null-nochute', 4000, None, {}, False, False, False)
