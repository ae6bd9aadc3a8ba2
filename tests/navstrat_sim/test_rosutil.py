"""rosutil helpers that need rospy but no master."""

import socket

import pytest

tcpros_pubsub = pytest.importorskip('rospy.impl.tcpros_pubsub')


@pytest.fixture
def restored_configure():
    original = tcpros_pubsub._configure_pub_socket
    yield
    tcpros_pubsub._configure_pub_socket = original


def nodelay(sock: socket.socket) -> int:
    return sock.getsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY)


def test_publisher_sockets_get_tcp_nodelay_even_when_the_subscriber_asks_for_nagle(restored_configure):
    from navstrat_sim.rosutil import _publish_without_nagle

    with socket.socket() as before:
        tcpros_pubsub._configure_pub_socket(before, False)
        assert nodelay(before) == 0  # rospy's own behaviour: Nagle stays on
    _publish_without_nagle()
    _publish_without_nagle()  # idempotent: wraps once
    with socket.socket() as sock:
        tcpros_pubsub._configure_pub_socket(sock, False)
        assert nodelay(sock) != 0
    assert tcpros_pubsub._configure_pub_socket.navstrat_nodelay
    assert not getattr(tcpros_pubsub._configure_pub_socket.__closure__[0].cell_contents, 'navstrat_nodelay', False)
