; Power through chains of power strips as derived predicates (PDDL 2.2).
; A node is powered when it is the wall source, or plugged into a socket
; of a live node; a strip is live when it is switched on and powered.
; `cold` is negation as failure on `powered` (one stratum higher).
(define (domain power)
  (:requirements :strips :typing :negative-preconditions :derived-predicates)
  (:types node socket)
  (:predicates (source ?n - node) (strip ?n - node) (on ?n - node)
               (socket-of ?s - socket ?n - node) (in ?x - node ?s - socket)
               (free ?s - socket) (loose ?x - node)
               (powered ?x - node) (live ?n - node) (cold ?x - node))
  (:derived (live ?n - node)
    (or (source ?n) (and (strip ?n) (on ?n) (powered ?n))))
  (:derived (powered ?x - node)
    (or (source ?x)
        (exists (?s - socket ?n - node)
          (and (in ?x ?s) (socket-of ?s ?n) (live ?n)))))
  (:derived (cold ?x - node) (not (powered ?x)))
  (:action plug
    :parameters (?x - node ?s - socket)
    :precondition (and (loose ?x) (free ?s) (not (socket-of ?s ?x)))
    :effect (and (in ?x ?s) (not (loose ?x)) (not (free ?s))))
  (:action unplug
    :parameters (?x - node ?s - socket)
    :precondition (in ?x ?s)
    :effect (and (not (in ?x ?s)) (loose ?x) (free ?s)))
  (:action switch-on
    :parameters (?n - node)
    :precondition (and (strip ?n) (not (on ?n)))
    :effect (on ?n))
  (:action switch-off
    :parameters (?n - node)
    :precondition (on ?n)
    :effect (not (on ?n))))
