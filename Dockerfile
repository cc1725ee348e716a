# The wolfnav project image: every service of compose.yaml runs from it.
FROM python:3.11-slim
WORKDIR /opt/wolfnav
COPY pyproject.toml README.md ./
COPY services ./services
COPY sim2d ./sim2d
COPY schemas ./schemas
RUN pip install --no-cache-dir . && mkdir -p /data
# numba compiles the planner's path-cost kernel into its cache once, here, not in every new container
RUN python -c "from wolfnav.planner import pathcost; print('path-cost kernel:', pathcost.warm_up())"
# Containers talk through the router only (client mode): no peer addresses to advertise across hosts.
ENV WOLFNAV_MODE=client WOLFNAV_CONNECT=tcp/router:7447
ENTRYPOINT ["wolfnav"]
CMD ["--help"]
