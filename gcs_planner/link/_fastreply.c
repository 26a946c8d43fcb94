/*
 * gcs_planner.link._fastreply: answer an upload's MISSION_REQUEST(_INT) datagrams in C.
 *
 * A mission upload is stop-and-wait and driven by the vehicle: each item costs one
 * round trip, and our share of it is the time from a request's arrival to the item's
 * departure. In Python that share is ~60-90 us on a loaded 2-core machine (select,
 * recvfrom, decode, bookkeeping, pack, sendto, each on a cold cache); here it is the
 * two system calls. Everything else (bookkeeping, the tlog, any other message, signed
 * links, TCP and serial) stays in Python: Replier.serve() returns after each datagram.
 *
 * Replier(payloads, item_msgid, item_crc_extra, request_crcs, vehicle_sysid,
 *         our_sysid, mission_type, clock)
 *   payloads       sequence of bytes: item seq -> MAVLink 2 payload, zero-trimmed
 *   request_crcs   {msgid: crc_extra} of the requests to answer (MISSION_REQUEST, _INT)
 *   clock          time.monotonic, called for the arrival time (the caller's clock)
 *
 * Replier.serve(fd, timeout_s, mav, lock) -> None on timeout, else
 *   (data, source_address, seq, frame, t_arrival): ``data`` the datagram received; when
 *   it was a request for one of our items (unsigned MAVLink 2, good CRC, from the
 *   vehicle, our mission type, addressed to us or to all, seq in range) the item went
 *   out to ``source_address`` as ``frame`` stamped with ``mav.seq`` (then incremented,
 *   as pymavlink does) and ``seq`` is its number; otherwise seq is -1 and frame None,
 *   and the caller handles ``data`` as usual. ``lock`` is the sender lock that guards
 *   ``mav.seq``; if another thread holds it the request is left to the caller too.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <poll.h>
#include <stdint.h>
#include <string.h>
#include <sys/socket.h>

#define V2_HEADER 10
#define MAX_DATAGRAM 2048
#define MAX_PAYLOAD 255

typedef struct {
    PyObject_HEAD
    PyObject *payloads; /* tuple of bytes */
    Py_ssize_t count;
    uint32_t item_msgid;
    uint8_t item_crc_extra;
    uint32_t req_id[2];
    uint8_t req_crc[2];
    int n_req;
    uint8_t vehicle_sysid;
    uint8_t our_sysid;
    uint8_t mission_type;
    PyObject *clock;
} Replier;

static inline uint16_t crc_accumulate(uint8_t byte, uint16_t crc)
{
    /* CRC-16/MCRF4XX, as MAVLink's checksum.h */
    uint8_t tmp = byte ^ (uint8_t)(crc & 0xff);
    tmp ^= (uint8_t)(tmp << 4);
    return (uint16_t)((crc >> 8) ^ ((uint16_t)tmp << 8) ^ ((uint16_t)tmp << 3) ^ (tmp >> 4));
}

static uint16_t crc_frame(const uint8_t *buf, size_t n, uint8_t extra)
{
    uint16_t crc = 0xFFFF;
    for (size_t i = 1; i < n; i++) /* the start byte is not covered */
        crc = crc_accumulate(buf[i], crc);
    return crc_accumulate(extra, crc);
}

static void Replier_dealloc(Replier *self)
{
    Py_XDECREF(self->payloads);
    Py_XDECREF(self->clock);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static int Replier_init(Replier *self, PyObject *args, PyObject *kwds)
{
    static char *kwlist[] = {"payloads", "item_msgid", "item_crc_extra", "request_crcs",
                             "vehicle_sysid", "our_sysid", "mission_type", "clock", NULL};
    PyObject *payloads, *request_crcs, *clock;
    unsigned int item_msgid, item_crc_extra, vehicle_sysid, our_sysid, mission_type;
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "OIIO!IIIO", kwlist, &payloads, &item_msgid,
                                     &item_crc_extra, &PyDict_Type, &request_crcs,
                                     &vehicle_sysid, &our_sysid, &mission_type, &clock))
        return -1;
    PyObject *tuple = PySequence_Tuple(payloads);
    if (tuple == NULL)
        return -1;
    for (Py_ssize_t i = 0; i < PyTuple_GET_SIZE(tuple); i++) {
        PyObject *p = PyTuple_GET_ITEM(tuple, i);
        if (!PyBytes_Check(p) || PyBytes_GET_SIZE(p) < 1 || PyBytes_GET_SIZE(p) > MAX_PAYLOAD) {
            Py_DECREF(tuple);
            PyErr_Format(PyExc_ValueError, "payload %zd: expected 1 to %d bytes", i, MAX_PAYLOAD);
            return -1;
        }
    }
    if (PyDict_GET_SIZE(request_crcs) < 1 || PyDict_GET_SIZE(request_crcs) > 2) {
        Py_DECREF(tuple);
        PyErr_SetString(PyExc_ValueError, "request_crcs: expected 1 or 2 {msgid: crc_extra} entries");
        return -1;
    }
    Py_ssize_t pos = 0;
    PyObject *key, *value;
    int n = 0;
    while (PyDict_Next(request_crcs, &pos, &key, &value)) {
        self->req_id[n] = (uint32_t)PyLong_AsUnsignedLong(key);
        self->req_crc[n] = (uint8_t)PyLong_AsUnsignedLong(value);
        n++;
    }
    if (PyErr_Occurred()) {
        Py_DECREF(tuple);
        return -1;
    }
    if (!PyCallable_Check(clock)) {
        Py_DECREF(tuple);
        PyErr_SetString(PyExc_TypeError, "clock: expected a callable (time.monotonic)");
        return -1;
    }
    Py_XSETREF(self->payloads, tuple);
    self->count = PyTuple_GET_SIZE(tuple);
    self->n_req = n;
    self->item_msgid = item_msgid;
    self->item_crc_extra = (uint8_t)item_crc_extra;
    self->vehicle_sysid = (uint8_t)vehicle_sysid;
    self->our_sysid = (uint8_t)our_sysid;
    self->mission_type = (uint8_t)mission_type;
    Py_INCREF(clock);
    Py_XSETREF(self->clock, clock);
    return 0;
}

/* seq of the item asked for, or -1 when ``buf`` is not one of our requests */
static long match_request(const Replier *self, const uint8_t *buf, ssize_t n)
{
    if (n < V2_HEADER + 2 || buf[0] != 0xFD || buf[2] != 0) /* MAVLink 2, unsigned */
        return -1;
    uint8_t len = buf[1];
    if (n != V2_HEADER + len + 2 || len > 5 || buf[5] != self->vehicle_sysid)
        return -1;
    uint32_t msgid = (uint32_t)buf[7] | (uint32_t)buf[8] << 8 | (uint32_t)buf[9] << 16;
    int k = -1;
    for (int i = 0; i < self->n_req; i++)
        if (self->req_id[i] == msgid)
            k = i;
    if (k < 0)
        return -1;
    uint16_t crc = crc_frame(buf, V2_HEADER + len, self->req_crc[k]);
    if ((crc & 0xff) != buf[n - 2] || (crc >> 8) != buf[n - 1])
        return -1;
    uint8_t payload[5] = {0, 0, 0, 0, 0}; /* MAVLink 2 trims trailing zeros */
    memcpy(payload, buf + V2_HEADER, len);
    long seq = (long)payload[0] | (long)payload[1] << 8;
    uint8_t target_system = payload[2], mission_type = payload[4];
    if (mission_type != self->mission_type || (target_system != 0 && target_system != self->our_sysid))
        return -1;
    if (seq >= self->count)
        return -1; /* out of range: the caller answers INVALID_SEQUENCE */
    return seq;
}

static PyObject *address_tuple(const struct sockaddr_storage *addr)
{
    char host[INET6_ADDRSTRLEN];
    if (addr->ss_family == AF_INET) {
        const struct sockaddr_in *a = (const struct sockaddr_in *)addr;
        inet_ntop(AF_INET, &a->sin_addr, host, sizeof host);
        return Py_BuildValue("(si)", host, ntohs(a->sin_port));
    }
    if (addr->ss_family == AF_INET6) {
        const struct sockaddr_in6 *a = (const struct sockaddr_in6 *)addr;
        inet_ntop(AF_INET6, &a->sin6_addr, host, sizeof host);
        return Py_BuildValue("(siII)", host, ntohs(a->sin6_port), ntohl(a->sin6_flowinfo), a->sin6_scope_id);
    }
    Py_RETURN_NONE;
}

/* lock.acquire(False): 1 acquired, 0 busy, -1 error */
static int try_acquire(PyObject *lock)
{
    PyObject *r = PyObject_CallMethod(lock, "acquire", "O", Py_False);
    if (r == NULL)
        return -1;
    int ok = PyObject_IsTrue(r);
    Py_DECREF(r);
    return ok;
}

static int release(PyObject *lock)
{
    PyObject *r = PyObject_CallMethod(lock, "release", NULL);
    if (r == NULL)
        return -1;
    Py_DECREF(r);
    return 0;
}

/* add ``by`` to the integer attribute ``name`` of ``obj``, modulo ``mod`` if > 0 */
static int bump(PyObject *obj, const char *name, long by, long mod)
{
    PyObject *v = PyObject_GetAttrString(obj, name);
    if (v == NULL)
        return -1;
    long x = PyLong_AsLong(v);
    Py_DECREF(v);
    if (x == -1 && PyErr_Occurred())
        return -1;
    x += by;
    if (mod > 0)
        x %= mod;
    PyObject *nv = PyLong_FromLong(x);
    if (nv == NULL)
        return -1;
    int rc = PyObject_SetAttrString(obj, name, nv);
    Py_DECREF(nv);
    return rc;
}

static PyObject *Replier_serve(Replier *self, PyObject *args)
{
    int fd;
    double timeout_s;
    PyObject *mav, *lock;
    if (!PyArg_ParseTuple(args, "idOO", &fd, &timeout_s, &mav, &lock))
        return NULL;
    uint8_t buf[MAX_DATAGRAM];
    struct sockaddr_storage src;
    socklen_t srclen = sizeof src;
    ssize_t n;
    int ready, err = 0;
    long seq;
    int timeout_ms = timeout_s <= 0 ? 0 : (int)(timeout_s * 1000.0 + 0.5);

    Py_BEGIN_ALLOW_THREADS
    struct pollfd pfd = {.fd = fd, .events = POLLIN, .revents = 0};
    ready = poll(&pfd, 1, timeout_ms);
    n = -1;
    if (ready > 0) {
        n = recvfrom(fd, buf, sizeof buf, MSG_DONTWAIT, (struct sockaddr *)&src, &srclen);
        if (n < 0)
            err = errno;
    } else if (ready < 0) {
        err = errno;
    }
    seq = n > 0 ? match_request(self, buf, n) : -1;
    Py_END_ALLOW_THREADS

    if (ready < 0) {
        if (err == EINTR) {
            if (PyErr_CheckSignals() < 0)
                return NULL;
            Py_RETURN_NONE;
        }
        errno = err;
        return PyErr_SetFromErrno(PyExc_OSError);
    }
    if (ready == 0 || n == 0)
        Py_RETURN_NONE;
    if (n < 0) {
        if (err == EAGAIN || err == EWOULDBLOCK || err == ECONNREFUSED || err == EINTR)
            Py_RETURN_NONE; /* as pymavlink's mavudp.recv: nothing after all */
        errno = err;
        return PyErr_SetFromErrno(PyExc_OSError);
    }
    PyObject *t_arrival = PyObject_CallNoArgs(self->clock);
    if (t_arrival == NULL)
        return NULL;
    PyObject *frame = NULL;
    if (seq >= 0) {
        int got = try_acquire(lock);
        if (got < 0) {
            Py_DECREF(t_arrival);
            return NULL;
        }
        if (got == 0) {
            seq = -1; /* another thread is sending: leave this one to the caller */
        } else {
            PyObject *mseq = PyObject_GetAttrString(mav, "seq");
            PyObject *sys = mseq ? PyObject_GetAttrString(mav, "srcSystem") : NULL;
            PyObject *comp = sys ? PyObject_GetAttrString(mav, "srcComponent") : NULL;
            long packet_seq = mseq ? PyLong_AsLong(mseq) : -1;
            long src_system = sys ? PyLong_AsLong(sys) : -1;
            long src_component = comp ? PyLong_AsLong(comp) : -1;
            Py_XDECREF(mseq);
            Py_XDECREF(sys);
            Py_XDECREF(comp);
            if (PyErr_Occurred()) {
                release(lock);
                Py_DECREF(t_arrival);
                return NULL;
            }
            PyObject *payload = PyTuple_GET_ITEM(self->payloads, seq);
            Py_ssize_t plen = PyBytes_GET_SIZE(payload);
            uint8_t out[V2_HEADER + MAX_PAYLOAD + 2];
            out[0] = 0xFD;
            out[1] = (uint8_t)plen;
            out[2] = 0;
            out[3] = 0;
            out[4] = (uint8_t)(packet_seq & 0xff);
            out[5] = (uint8_t)src_system;
            out[6] = (uint8_t)src_component;
            out[7] = (uint8_t)(self->item_msgid & 0xff);
            out[8] = (uint8_t)(self->item_msgid >> 8 & 0xff);
            out[9] = (uint8_t)(self->item_msgid >> 16 & 0xff);
            memcpy(out + V2_HEADER, PyBytes_AS_STRING(payload), (size_t)plen);
            uint16_t crc = crc_frame(out, V2_HEADER + (size_t)plen, self->item_crc_extra);
            out[V2_HEADER + plen] = (uint8_t)(crc & 0xff);
            out[V2_HEADER + plen + 1] = (uint8_t)(crc >> 8);
            size_t total = V2_HEADER + (size_t)plen + 2;
            ssize_t sent;
            Py_BEGIN_ALLOW_THREADS
            sent = sendto(fd, out, total, 0, (struct sockaddr *)&src, srclen);
            Py_END_ALLOW_THREADS
            /* a failed send is silence, as in VehicleLink.send: the caller's timer re-sends */
            (void)sent;
            int rc = bump(mav, "seq", 1, 256);
            if (rc == 0)
                rc = bump(mav, "total_packets_sent", 1, 0);
            if (rc == 0)
                rc = bump(mav, "total_bytes_sent", (long)total, 0);
            if (release(lock) < 0 || rc < 0) {
                Py_DECREF(t_arrival);
                return NULL;
            }
            frame = PyBytes_FromStringAndSize((const char *)out, (Py_ssize_t)total);
            if (frame == NULL) {
                Py_DECREF(t_arrival);
                return NULL;
            }
        }
    }
    if (frame == NULL) {
        Py_INCREF(Py_None);
        frame = Py_None;
    }
    PyObject *addr = address_tuple(&src);
    if (addr == NULL) {
        Py_DECREF(frame);
        Py_DECREF(t_arrival);
        return NULL;
    }
    return Py_BuildValue("(y#NlNN)", (const char *)buf, (Py_ssize_t)n, addr, seq, frame, t_arrival);
}

static PyMethodDef Replier_methods[] = {
    {"serve", (PyCFunction)Replier_serve, METH_VARARGS,
     "serve(fd, timeout_s, mav, lock): wait for one datagram; answer it if it is a request "
     "for one of our items. None on timeout, else (data, source, seq, frame, t_arrival)."},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject ReplierType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "gcs_planner.link._fastreply.Replier",
    .tp_doc = PyDoc_STR("Answers an upload's mission requests from pre-packed item payloads."),
    .tp_basicsize = sizeof(Replier),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Replier_init,
    .tp_dealloc = (destructor)Replier_dealloc,
    .tp_methods = Replier_methods,
};

static PyObject *crc_py(PyObject *module, PyObject *args)
{
    Py_buffer data;
    unsigned int extra;
    (void)module;
    if (!PyArg_ParseTuple(args, "y*I", &data, &extra))
        return NULL;
    uint16_t crc = 0xFFFF;
    const uint8_t *p = data.buf;
    for (Py_ssize_t i = 0; i < data.len; i++)
        crc = crc_accumulate(p[i], crc);
    crc = crc_accumulate((uint8_t)extra, crc);
    PyBuffer_Release(&data);
    return PyLong_FromLong(crc);
}

static PyMethodDef module_methods[] = {
    {"crc", crc_py, METH_VARARGS, "crc(data, crc_extra): MAVLink's CRC of data then crc_extra (for tests)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_fastreply", "Mission-request replies in C (see _fastreply.c).", -1,
    module_methods,
};

PyMODINIT_FUNC PyInit__fastreply(void)
{
    if (PyType_Ready(&ReplierType) < 0)
        return NULL;
    PyObject *m = PyModule_Create(&module);
    if (m == NULL)
        return NULL;
    Py_INCREF(&ReplierType);
    if (PyModule_AddObject(m, "Replier", (PyObject *)&ReplierType) < 0) {
        Py_DECREF(&ReplierType);
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
