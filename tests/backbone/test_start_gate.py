"""The start gate that holds a prestarted service before its session opens (wolfnav run's sim)."""
import os
import threading

from wolfnav.bus import service


def gate(monkeypatch):
    read_end, write_end = os.pipe()
    monkeypatch.setenv(service.GATE_ENV, str(read_end))
    return write_end


def test_without_a_gate_a_service_goes_on_at_once(monkeypatch):
    monkeypatch.delenv(service.GATE_ENV, raising=False)
    assert service._wait_for_gate(threading.Event())


def test_a_byte_on_the_gate_lets_the_service_go_on(monkeypatch):
    w = gate(monkeypatch)
    os.write(w, b"1")
    assert service._wait_for_gate(threading.Event())
    assert service.GATE_ENV not in os.environ  # not handed on to anything it starts
    os.close(w)


def test_a_gate_closed_without_the_byte_means_the_launcher_is_gone(monkeypatch):
    w = gate(monkeypatch)
    os.close(w)
    assert not service._wait_for_gate(threading.Event())


def test_a_stop_signal_while_held_ends_the_wait(monkeypatch):
    w = gate(monkeypatch)
    stop = threading.Event()
    threading.Timer(0.1, stop.set).start()
    assert not service._wait_for_gate(stop)
    os.close(w)
