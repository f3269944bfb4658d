"""
The ROS domain blocks of concurrent test runs (test/domains.py), with locks in a private folder.

Each claim runs in its own process, as concurrent suites do: two live claims get disjoint
blocks, a killed process's block is taken by the next claim, a full range is refused with a
line naming the IDs held, a held ID is stepped over, and a CRANE_TEST_DOMAIN_SHIFT run's IDs
are kept off.

The table of test numbers (``domains.NUMBERS``) gives each number one file, inside the block,
and names only files that exist; ``shifted`` refuses a number to any other file, found on the
call stack through the helpers (or by PYTEST_CURRENT_TEST for a conftest fixture). A scan of
``test/`` finds every literal number handed to ``shifted``, ``domain``, a ``DOMAIN`` constant
or a helper's ``domain`` parameter, and each must be its file's: a new number fails here before
any DDS test runs.
"""

import ast
from concurrent.futures import ThreadPoolExecutor
import os
from pathlib import Path
import signal
import subprocess
import sys

import domains
import pytest

TEST_DIR = Path(__file__).resolve().parent
REPO = TEST_DIR.parent
HOLDER = """
import sys
sys.path.insert(0, sys.argv[1])
import domains
args = dict(lock_dir=sys.argv[2], size=int(sys.argv[3]), first=1, last=int(sys.argv[4]))
try:
    block = domains.claim(**args)
except domains.NoFreeBlock as exc:
    print('none', exc, flush=True)
    sys.exit(3)
print(' '.join(map(str, block.ids)), flush=True)
sys.stdin.read()                  # hold the locks until stdin closes (or the process dies)
"""


class Holder:
    """A process holding a claimed block until closed or killed."""

    def __init__(self, lock_dir, size=5, last=20):
        self.process = subprocess.Popen(
            [sys.executable, '-c', HOLDER, str(TEST_DIR), str(lock_dir), str(size), str(last)],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        self.line = self.process.stdout.readline().strip()

    @property
    def ids(self):
        return [int(i) for i in self.line.split()]

    def close(self):
        if self.process.poll() is None:
            self.process.stdin.close()
            self.process.wait(timeout=60)

    def kill(self):
        self.process.send_signal(signal.SIGKILL)
        self.process.wait(timeout=60)


@pytest.fixture
def holders(tmp_path):
    started = []

    def start(**kwargs):
        started.append(Holder(tmp_path, **kwargs))
        return started[-1]

    yield start
    for holder in started:
        holder.kill()


def test_two_live_claims_get_disjoint_blocks_and_a_dead_ones_block_is_reused(holders):
    first, second = holders(), holders()
    assert first.ids == [1, 2, 3, 4, 5]
    assert second.ids == [6, 7, 8, 9, 10]
    first.kill()                                  # SIGKILL: no clean-up runs
    third = holders()
    assert third.ids == [1, 2, 3, 4, 5]
    second.close()
    assert holders().ids == [6, 7, 8, 9, 10]


def test_a_full_range_is_refused_naming_the_held_ids(holders, tmp_path):
    holders(size=10, last=20)
    holders(size=10, last=20)
    refused = holders(size=10, last=20)
    assert refused.process.wait(timeout=60) == 3
    assert refused.line.startswith('none only 0 of the 10 ROS domain IDs the DDS tests need '
                                   'are free in 1..20 (held by other test runs: 1-20;')
    assert domains.SHIFT_VARIABLE in refused.line


def test_a_block_takes_the_lowest_free_ids_around_a_held_one(tmp_path):
    fd = domains.try_lock(3, tmp_path)
    try:
        block = domains.claim(size=4, lock_dir=tmp_path, first=1, last=20)
        assert block.ids == [1, 2, 4, 5]
        assert 'ROS domains 1-2, 4-5 (test numbers 0-3' in block.describe()
        assert domains.try_lock(5, tmp_path) is None      # held by this process's block
        block.release()
        again = domains.try_lock(5, tmp_path)
        assert again is not None
        os.close(again)
    finally:
        os.close(fd)


def test_a_shifted_run_locks_its_ids_and_names_those_held_elsewhere(tmp_path):
    other = domains.claim(size=3, lock_dir=tmp_path, first=1, last=20)
    try:
        block = domains.shifted_block(231, size=5, lock_dir=tmp_path)
        assert block.ids == [231, 232, 0, 1, 2]
        assert block.held == [1, 2]
        assert 'held by another run: 1-2' in block.describe()
        with pytest.raises(domains.NoFreeBlock, match=r'only 17 of the 20 .*held by other '
                           r'test runs: 1-3;'):
            domains.claim(size=20, lock_dir=tmp_path, first=1, last=20)
        block.release()
    finally:
        other.release()


def test_numbers_outside_the_block_are_refused():
    block = domains.Block(range(10, 15), [])
    assert block.domain(0) == 10 and block.domain(4) == 14
    with pytest.raises(ValueError, match=r'test domain number 5 is outside 0\.\.4'):
        block.domain(5)


def test_this_session_holds_its_block_and_its_children_inherit_it():
    block = domains.claim_session()
    assert os.environ['ROS_DOMAIN_ID'] == str(block.domain(0))
    path, numbers = next(iter(domains.NUMBERS.items()))
    assert asked_from(path, numbers[-1]) == block.domain(numbers[-1])
    if block.shift is None:
        assert len(set(block.ids)) == domains.BLOCK == len(block.ids)
        assert 1 <= min(block.ids) and max(block.ids) <= domains.MAX_DOMAIN_ID
        assert all(domains.try_lock(i) is None for i in block.ids)
    child = subprocess.run([sys.executable, '-c', 'import os; print(os.environ["ROS_DOMAIN_ID"])'],
                           capture_output=True, text=True, timeout=60)
    assert child.stdout.strip() == str(block.domain(0))


# --- the test numbers of each file ---------------------------------------------------------------

def asked_from(test_file, number, helper_file='test/shell_sim.py'):
    """Return ``domains.shifted(number)`` asked by ``test_file``'s code through a helper's."""
    helper = {'domains': domains}
    exec(compile('def ask(number):\n    return domains.shifted(number)\n',
                 str(REPO / helper_file), 'exec'), helper)
    caller = {'ask': helper['ask']}
    exec(compile(f'result = ask({number!r})\n', str(REPO / test_file), 'exec'), caller)
    return caller['result']


def test_the_table_has_one_file_per_number_inside_the_block_and_only_files_that_exist():
    assert domains.table_problems() == []
    assert all(isinstance(numbers, tuple) for numbers in domains.NUMBERS.values())
    faulty = {'test/ros/test_node.py': (10, 77), 'test/ros/test_soak.py': (10, 0),
              'test/ros/test_gone.py': (3,)}
    assert domains.table_problems(faulty) == [
        'test/ros/test_gone.py owns test numbers but does not exist',
        'test/ros/test_soak.py: test number 0 is outside 1..76',
        'test number 10 is declared by test/ros/test_node.py and test/ros/test_soak.py',
        'test/ros/test_node.py: test number 77 is outside 1..76']


def test_a_number_is_given_to_its_file_only_named_through_the_helpers(monkeypatch):
    block = domains.claim_session()
    monkeypatch.setattr(domains, 'NUMBERS', {'test/ros/test_node.py': (10, 11),
                                             'test/ros/test_soak.py': (12, 13),
                                             'test/tools/test_teleop.py': (13,)})
    assert asked_from('test/ros/test_node.py', 11) == block.domain(11)
    assert asked_from('test/ros/test_node.py', '10') == block.domain(10)   # ROS_DOMAIN_ID text
    # The running test's file, when it calls a helper function of another test file.
    assert asked_from('test/ros/test_soak.py', 12, 'test/ros/test_node.py') == block.domain(12)
    with pytest.raises(domains.NotOwned) as refused:
        asked_from('test/ros/test_node.py', 12)
    assert str(refused.value) == (
        'test domain number 12 belongs to test/ros/test_soak.py, not to test/ros/test_node.py '
        '(NUMBERS in test/domains.py; free numbers: 1-9, 14-76)')
    with pytest.raises(domains.NotOwned) as refused:
        asked_from('test/tools/test_replay.py', 9)
    assert str(refused.value) == (
        'test domain number 9 is not declared for test/tools/test_replay.py: add it to the line '
        'of that file (NUMBERS in test/domains.py; free numbers: 1-9, 14-76)')
    with pytest.raises(domains.NotOwned, match=r'^test domain number 13 asked for by '
                       r'test/ros/test_soak\.py is declared by test/ros/test_soak\.py and '
                       r'test/tools/test_teleop\.py: one file each'):
        asked_from('test/ros/test_soak.py', 13)


def test_without_a_test_file_on_the_stack_pytest_current_test_names_it(monkeypatch):
    monkeypatch.setattr(domains, 'NUMBERS', {'test/ros/test_node.py': (10,)})
    outside = ThreadPoolExecutor(max_workers=1)             # a thread: no test frame above
    try:
        for node_id in ('test/ros/test_node.py::test_x[domain10] (setup)',
                        'ros/test_node.py::test_x (call)',                  # rootdir test/
                        f'{REPO.name}/test/ros/test_node.py::test_x (teardown)'):
            monkeypatch.setenv('PYTEST_CURRENT_TEST', node_id)
            assert outside.submit(domains.calling_test_file).result() == 'test/ros/test_node.py'
            assert outside.submit(domains.shifted, 10).result() == \
                domains.claim_session().domain(10)
        monkeypatch.setenv('PYTEST_CURRENT_TEST', 'test/ros/test_nothing.py::test_x (call)')
        assert outside.submit(domains.calling_test_file).result() is None
        monkeypatch.delenv('PYTEST_CURRENT_TEST')
        with pytest.raises(domains.NotOwned, match=r'^test domain number 10 is asked for '
                           r'outside a test file .*; its owner is test/ros/test_node\.py'):
            outside.submit(domains.shifted, 10).result()
    finally:
        outside.shutdown()
    assert domains.calling_test_file() == 'test/test_domains.py'


def test_the_harness_decorator_refuses_a_number_while_the_file_is_collected():
    pytest.importorskip('rclpy')
    caller = {}
    code = 'import node_harness\nnode_harness.domain({})\n'
    owner, numbers = next((path, n) for path, n in domains.NUMBERS.items()
                          if path != 'test/ros/test_node.py')
    exec(compile(code.format(domains.NUMBERS['test/ros/test_node.py'][0]),
                 str(REPO / 'test/ros/test_node.py'), 'exec'), caller)
    with pytest.raises(domains.NotOwned, match=rf'^test domain number {numbers[0]} belongs to '
                       rf'{owner}, not to test/ros/test_node\.py'):
        exec(compile(code.format(numbers[0]), str(REPO / 'test/ros/test_node.py'), 'exec'),
             caller)


# --- the scan of test/ for literal numbers -------------------------------------------------------

DOMAIN_PARAMETERS = ('domain', 'domain_id')


def parsed(path):
    return ast.parse(Path(path).read_text(), filename=str(path))


def domain_parameters(tree):
    """
    Return ``{name: index}`` of the callables of ``tree`` with a domain parameter.

    A class counts by its ``__init__`` (``self`` left out); a function that returns or yields
    one of its own inner functions (a fixture's factory) counts as that function.
    """
    found = {}

    def index_of(function, method=False):
        names = [a.arg for a in function.args.posonlyargs + function.args.args][int(method):]
        return next((i for i, name in enumerate(names) if name in DOMAIN_PARAMETERS), None)

    methods = {id(f) for c in ast.walk(tree) if isinstance(c, ast.ClassDef) for f in c.body}
    for node in ast.walk(tree):
        if isinstance(node, ast.ClassDef):
            init = next((f for f in node.body if isinstance(f, ast.FunctionDef)
                         and f.name == '__init__'), None)
            if init is not None and index_of(init, method=True) is not None:
                found[node.name] = index_of(init, method=True)
        elif isinstance(node, ast.FunctionDef) and id(node) not in methods:
            if index_of(node) is not None:
                found[node.name] = index_of(node)
            inner = {f.name: index_of(f) for f in node.body if isinstance(f, ast.FunctionDef)
                     and index_of(f) is not None}
            for given in ast.walk(node):
                if isinstance(given, (ast.Return, ast.Yield)) and \
                        isinstance(given.value, ast.Name) and given.value.id in inner:
                    found[node.name] = inner[given.value.id]
    return found


HELPER_MODULES = sorted(p.stem for p in TEST_DIR.glob('*.py')
                        if not p.name.startswith('test_')
                        and p.name not in ('conftest.py', 'domains.py'))  # domains: raw IDs


def helper_parameters():
    found = {}
    for name in HELPER_MODULES:
        found.update(domain_parameters(parsed(TEST_DIR / f'{name}.py')))
    return found


def constants_of(body):
    """Return ``{name: value}`` of the ``name = <int or digits>`` assignments in ``body``."""
    found = {}
    for node in body:
        for sub in ast.walk(node) if not isinstance(node, ast.FunctionDef) else [node]:
            if isinstance(sub, ast.Assign) and isinstance(sub.value, ast.Constant):
                value = number_of(sub.value, {})
                for target in sub.targets:
                    if isinstance(target, ast.Name) and value is not None:
                        found[target.id] = value
    return found


def number_of(node, names):
    """Return the integer ``node`` stands for: a literal, a known name, a sum; else None."""
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool):
            return None
        if isinstance(node.value, int):
            return node.value
        if isinstance(node.value, str) and node.value.strip().isdigit():
            return int(node.value)
        return None
    if isinstance(node, ast.Name):
        return names.get(node.id)
    if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Add, ast.Sub)):
        left, right = number_of(node.left, names), number_of(node.right, names)
        if left is None or right is None:
            return None
        return left + right if isinstance(node.op, ast.Add) else left - right
    return None


def callee(call):
    """Return (module or None, name) of a call's function: ``f(...)``, ``module.f(...)``."""
    if isinstance(call.func, ast.Name):
        return None, call.func.id
    if isinstance(call.func, ast.Attribute) and isinstance(call.func.value, ast.Name):
        return call.func.value.id, call.func.attr
    return None, None


def numbers_handed_over(tree, helpers):
    """
    Return ``[(line, number), ...]``: the literal test numbers that ``tree`` hands over.

    Those given to ``shifted``, to ``domain`` (node_harness's), to a callable with a domain
    parameter (of the file, else of a helper module), the defaults of such parameters, and the
    values of upper-case names with DOMAIN in them. Names are resolved in the enclosing
    function, then at the module level.
    """
    local = domain_parameters(tree)
    found = []

    def visit(node, names):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            names = dict(names, **constants_of(node.body))
            arguments = node.args.posonlyargs + node.args.args
            defaults = dict(zip([a.arg for a in arguments][-len(node.args.defaults) or
                                                           len(arguments):],
                                node.args.defaults))
            defaults.update((a.arg, d) for a, d in zip(node.args.kwonlyargs,
                                                       node.args.kw_defaults) if d is not None)
            for name, default in defaults.items():
                if name in DOMAIN_PARAMETERS and number_of(default, names) is not None:
                    found.append((default.lineno, number_of(default, names)))
        if isinstance(node, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id.isupper() and 'DOMAIN' in t.id
                for t in node.targets) and number_of(node.value, names) is not None:
            found.append((node.lineno, number_of(node.value, names)))
        if isinstance(node, ast.Call):
            module, name = callee(node)
            index, keyword = None, None
            if name == 'shifted' or (name == 'domain' and module in (None, 'node_harness')):
                index, keyword = 0, 'number'
            elif module is None and name in local:
                index = local[name]
            elif module in (None, *HELPER_MODULES) and name in helpers and \
                    not (module is None and name in local):
                index = helpers[name]
            if index is not None:
                given = node.args[index] if index < len(node.args) else next(
                    (k.value for k in node.keywords if k.arg in (*DOMAIN_PARAMETERS, keyword)),
                    None)
                if given is not None and number_of(given, names) is not None:
                    found.append((node.lineno, number_of(given, names)))
        for child in ast.iter_child_nodes(node):
            visit(child, names)

    visit(tree, constants_of(tree.body))
    return found


SNIPPET = """
DOMAIN = 31
EMPTY_DOMAIN = '32'
TIMEOUT = 5


def start_replay(path, domain_id, *args):
    pass


def run_sim(args, domain=33, timeout=TIMEOUT):
    pass


def ros_on():
    def make(domain):
        pass
    yield make


@domain(34)
def test_in_process(ros):
    ros.start(payload=35)


def test_processes(tmp_path, ros_on):
    number = 36
    env = dict(ROS_DOMAIN_ID=str(domains.shifted(number)))
    probe = Probe(DOMAIN + 6, timeout=TIMEOUT)
    sim = shell_sim.Sim(38, tmp_path)
    start_replay(tmp_path, 39, '--rate', 2)
    ros_on(40)
    tool_env(domain=41)
    block.domain(42)                                          # not a test number
"""


def test_the_scan_finds_every_way_a_number_is_handed_over():
    found = numbers_handed_over(ast.parse(SNIPPET), helper_parameters())
    assert sorted(n for _, n in found) == [31, 32, 33, 34, 36, 37, 38, 39, 40, 41]


def test_every_literal_number_in_test_is_one_its_file_owns_and_every_owned_one_is_used():
    helpers = helper_parameters()
    assert {'Probe', 'Ros', 'Sim', 'tool_env', 'crane_here'} <= set(helpers)
    used, wrong = {}, []
    for path in sorted(TEST_DIR.rglob('*.py')):
        name = path.relative_to(REPO).as_posix()
        if name == 'test/domains.py':                     # the allocator: raw domain IDs
            continue
        for line, number in numbers_handed_over(parsed(path), helpers):
            used.setdefault(name, set()).add(number)
            owners = domains.owners().get(number, [])
            if owners != [name]:
                wrong.append(f'{name}:{line}: test number {number} is '
                             f'{"owned by " + " and ".join(owners) if owners else "undeclared"}')
    assert wrong == [], f'free numbers: {domains.compact(domains.free_numbers())}'
    unused = {path: sorted(set(numbers) - used.get(path, set()))
              for path, numbers in domains.NUMBERS.items()}
    assert {path: n for path, n in unused.items() if n} == {}, 'declared, used nowhere'
    assert len(used) >= 25                      # the scan sees the DDS test files
